#include "posetree/encoder/model_file.h"

#include <cmath>

#include "posetree/core/atomic_file.h"
#include "posetree/encoder/byte_io.h"

namespace posetree::encoder {
namespace {

constexpr std::string_view kMagic = "PTENCODR";
// The largest model file we agree to read (a 4096-unit model is far below this).
constexpr std::size_t kMaxModelBytes = std::size_t{2} << 30;

Error model_error(const std::string& source, const std::string& what) {
  return Error{source + ": encoder model: " + what};
}

}  // namespace

std::string serialize_model(const EncoderModel<float>& m) {
  std::string out(kMagic);
  put_u32(out, kModelFormatVersion);
  const EncoderConfig& c = m.config;
  for (int v : {c.input_dim, c.hidden, c.code_dim, c.decoder_width, c.context, c.segment}) {
    put_u32(out, static_cast<std::uint32_t>(v));
  }
  put_u64(out, static_cast<std::uint64_t>(m.params.size()));
  put_f32(out, m.input_scale);
  for (float v : m.input_mean) put_f32(out, v);
  for (float v : m.params) put_f32(out, v);
  put_u64(out, fnv1a64(out));
  return out;
}

Result<EncoderModel<float>> deserialize_model(std::string_view bytes, const std::string& source) {
  if (bytes.size() < kMagic.size() || bytes.substr(0, kMagic.size()) != kMagic) {
    return model_error(source, "not a posetree encoder model (bad magic)");
  }
  ByteReader r(bytes.substr(kMagic.size()));
  const std::uint32_t version = r.u32();
  if (r.failed()) return model_error(source, "truncated header");
  if (version != kModelFormatVersion) {
    return model_error(source, "format version " + std::to_string(version) +
                                   " (this build reads version " +
                                   std::to_string(kModelFormatVersion) + ")");
  }
  EncoderConfig c;
  for (int* field :
       {&c.input_dim, &c.hidden, &c.code_dim, &c.decoder_width, &c.context, &c.segment}) {
    const std::uint32_t v = r.u32();
    *field = v > 1000000 ? -1 : static_cast<int>(v);
  }
  const std::uint64_t count = r.u64();
  if (r.failed()) return model_error(source, "truncated header");
  Status valid = validate_config(c);
  if (!valid) return model_error(source, valid.error().message);
  EncoderModel<float> m;
  m.config = c;
  m.layout = make_layout(c);
  if (count != static_cast<std::uint64_t>(m.layout.total)) {
    return model_error(source, "holds " + std::to_string(count) + " weights, its shape needs " +
                                   std::to_string(m.layout.total));
  }
  const std::size_t body = 4 * (1 + static_cast<std::size_t>(c.input_dim) + count) + 8;
  if (r.remaining() != body) {
    return model_error(source, "size " + std::to_string(bytes.size()) + " bytes, expected " +
                                   std::to_string(bytes.size() - r.remaining() + body) +
                                   (r.remaining() < body ? " (truncated)" : " (trailing bytes)"));
  }
  m.input_scale = r.f32();
  m.input_mean.resize(c.input_dim);
  for (float& v : m.input_mean) v = r.f32();
  m.params.resize(count);
  for (float& v : m.params) v = r.f32();
  const std::size_t checked = bytes.size() - 8;
  if (r.u64() != fnv1a64(bytes.substr(0, checked))) {
    return model_error(source, "checksum mismatch (the file is corrupted)");
  }
  if (!(m.input_scale > 0) || !std::isfinite(m.input_scale)) {
    return model_error(source, "input scale is not a positive finite number");
  }
  for (float v : m.input_mean) {
    if (!std::isfinite(v)) return model_error(source, "input mean holds NaN or infinity");
  }
  for (const ParamBlock& b : m.layout.blocks) {
    for (std::int64_t k = 0; k < b.size(); ++k) {
      if (!std::isfinite(m.params[b.offset + k])) {
        return model_error(source, "weights " + b.name + " hold NaN or infinity");
      }
    }
  }
  return m;
}

Status write_model(const std::string& path, const EncoderModel<float>& model) {
  return write_file_atomically(path, serialize_model(model));
}

Result<EncoderModel<float>> read_model(const std::string& path) {
  Result<std::string> bytes = read_binary_file(path, kMaxModelBytes);
  if (!bytes) return bytes.error();
  return deserialize_model(bytes.value(), path);
}

}  // namespace posetree::encoder
