// The inference kernel table of one instruction-set build (compiled once per build, see
// index/encoder/CMakeLists.txt): batches of segments through the forward pass.
#include <algorithm>
#include <vector>

#include "posetree/encoder/forward.h"
#include "posetree/encoder/kernels.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {
namespace {

// How many runs share one forward pass; more only adds padding at this size.
constexpr int kRunsPerBatch = 16;

// The tape and the batch lists, reused from call to call.
struct EncodeState {
  ForwardTape<float> tape;
  std::vector<const float*> seqs;
  std::vector<int> lengths;
};

void* create_state() {
  return new EncodeState;
}

void destroy_state(void* state) {
  delete static_cast<EncodeState*>(state);
}

void encode_segments(void* state, const EncoderModel<float>& model, const float* poses,
                     const Segment* segs, std::size_t count, float* codes,
                     std::int64_t only_frame) {
  EncodeState& ws = *static_cast<EncodeState*>(state);
  ForwardTape<float>& tape = ws.tape;
  const int D = model.config.input_dim;
  const int C = model.config.code_dim;
  if (only_frame >= 0 && count == 1) {
    // One frame's code: neither LSTM needs to run past it.
    ws.seqs.assign(1, poses + segs[0].input_begin * D);
    ws.lengths.assign(1, segs[0].length());
    load_batch(model, ws.seqs, ws.lengths, tape);
    run_encoder_step(model, static_cast<int>(only_frame - segs[0].input_begin), tape, codes);
    return;
  }
  for (std::size_t first = 0; first < count; first += kRunsPerBatch) {
    const std::size_t last = std::min(count, first + kRunsPerBatch);
    ws.seqs.clear();
    ws.lengths.clear();
    for (std::size_t k = first; k < last; ++k) {
      ws.seqs.push_back(poses + segs[k].input_begin * D);
      ws.lengths.push_back(segs[k].length());
    }
    load_batch(model, ws.seqs, ws.lengths, tape);
    run_encoder(model, tape);
    for (std::size_t k = first; k < last; ++k) {
      const Segment& s = segs[k];
      const int b = static_cast<int>(k - first);
      for (std::int64_t f = s.code_begin; f < s.code_end; ++f) {
        if (only_frame >= 0 && f != only_frame) continue;
        const int t = static_cast<int>(f - s.input_begin);
        float* row = only_frame >= 0 ? codes : codes + f * C;
        Eigen::Map<Eigen::VectorXf>(row, C) = tape.z.col(tape.shape.col(t, b));
      }
    }
  }
}

constexpr EncodeKernels kTable = {create_state, destroy_state, encode_segments};

}  // namespace
}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder

extern "C" __attribute__((visibility("default"))) const posetree::encoder::EncodeKernels*
POSETREE_ENCODER_ENTRY(encode)() {
  return &posetree::encoder::kTable;
}
