#include "posetree/encoder/model.h"

#include <cmath>

#include "posetree/encoder/seeded_random.h"

namespace posetree::encoder {
namespace {

// Bounds that keep a bad file or flag from asking for gigabytes.
constexpr int kMaxInput = 4096;
constexpr int kMaxHidden = 4096;
constexpr int kMaxCode = 4096;
constexpr int kMaxDecoder = 8192;
constexpr int kMaxContext = 600;
constexpr int kMaxSegment = 100000;

Status check_range(const char* field, int value, int max) {
  if (value < 1 || value > max) {
    return Error{"encoder config: " + std::string(field) + " = " + std::to_string(value) +
                 " is outside 1.." + std::to_string(max)};
  }
  return Ok{};
}

}  // namespace

Status validate_config(const EncoderConfig& c) {
  for (const Status& s :
       {check_range("input_dim", c.input_dim, kMaxInput),
        check_range("hidden", c.hidden, kMaxHidden), check_range("code_dim", c.code_dim, kMaxCode),
        check_range("decoder_width", c.decoder_width, kMaxDecoder),
        check_range("context", c.context + 1, kMaxContext + 1),
        check_range("segment", c.segment, kMaxSegment)}) {
    if (!s) return s;
  }
  return Ok{};
}

ParamLayout make_layout(const EncoderConfig& c) {
  const int h4 = 4 * c.hidden;
  const int wc = c.decoder_width + c.code_dim;
  ParamLayout layout;
  auto add = [&layout](const char* name, int rows, int cols) {
    layout.blocks.push_back({name, rows, cols, layout.total});
    layout.total += static_cast<std::int64_t>(rows) * cols;
  };
  add("fwd.Wx", h4, c.input_dim);
  add("fwd.Wh", h4, c.hidden);
  add("fwd.b", h4, 1);
  add("bwd.Wx", h4, c.input_dim);
  add("bwd.Wh", h4, c.hidden);
  add("bwd.b", h4, 1);
  add("code.W", c.code_dim, 2 * c.hidden);
  add("code.b", c.code_dim, 1);
  add("dec1.W", c.decoder_width, c.code_dim);
  add("dec1.b", c.decoder_width, 1);
  add("dec2.W", c.decoder_width, wc);
  add("dec2.b", c.decoder_width, 1);
  add("out.W", c.output_dim(), wc);
  add("out.b", c.output_dim(), 1);
  return layout;
}

template <class S>
EncoderModel<S> init_model(const EncoderConfig& config, std::uint64_t seed) {
  EncoderModel<S> m;
  m.config = config;
  m.layout = make_layout(config);
  m.input_mean.assign(config.input_dim, S(0));
  m.params.assign(m.layout.total, S(0));
  SeededRandom rng(seed);
  // Weight blocks get uniform ±1/sqrt(fan-in); biases start at zero.
  for (const ParamBlock& b : m.layout.blocks) {
    if (b.cols == 1) continue;
    const double bound = 1.0 / std::sqrt(static_cast<double>(b.cols));
    for (std::int64_t k = 0; k < b.size(); ++k) {
      m.params[b.offset + k] = static_cast<S>((2 * rng.uniform() - 1) * bound);
    }
  }
  // A forget bias of 1 lets gradients flow through time from the start.
  for (BlockId id : {kFwdB, kBwdB}) {
    const ParamBlock& b = m.layout.blocks[id];
    for (int r = config.hidden; r < 2 * config.hidden; ++r) m.params[b.offset + r] = S(1);
  }
  return m;
}

template EncoderModel<float> init_model<float>(const EncoderConfig&, std::uint64_t);
template EncoderModel<double> init_model<double>(const EncoderConfig&, std::uint64_t);

}  // namespace posetree::encoder
