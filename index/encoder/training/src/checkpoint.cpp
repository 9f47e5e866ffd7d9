#include "posetree/encoder/checkpoint.h"

#include "posetree/core/atomic_file.h"
#include "posetree/encoder/byte_io.h"
#include "posetree/encoder/model_file.h"

namespace posetree::encoder {
namespace {

constexpr std::string_view kMagic = "PTENCCKP";
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kMaxCheckpointBytes = std::size_t{8} << 30;

// The options a resumed run must share with the one that wrote the checkpoint.
std::string options_bytes(const TrainOptions& o) {
  std::string out;
  put_u64(out, o.seed);
  put_f64(out, o.beta);
  put_u32(out, static_cast<std::uint32_t>(o.epochs));
  put_u32(out, static_cast<std::uint32_t>(o.batch_segments));
  put_u32(out, static_cast<std::uint32_t>(o.threads));
  put_f64(out, o.lr_start);
  put_f64(out, o.lr_end);
  put_f64(out, o.clip_norm);
  if (o.budget_segments > 0) {  // absent for epochs, so earlier checkpoints still resume
    put_u64(out, static_cast<std::uint64_t>(o.budget_segments));
    put_u32(out, static_cast<std::uint32_t>(o.round_segments));
  }
  if (o.augmentation.enabled()) {  // likewise absent when off
    put_f64(out, o.augmentation.rest_degrees);
    put_f64(out, o.augmentation.bone_length);
  }
  return out;
}

}  // namespace

Status write_checkpoint(const std::string& path, const Checkpoint& c, const TrainOptions& o) {
  std::string out(kMagic);
  put_u32(out, kVersion);
  const std::string opts = options_bytes(o);
  put_u64(out, opts.size());
  out += opts;
  const std::string model = serialize_model(c.model);
  put_u64(out, model.size());
  out += model;
  put_u32(out, static_cast<std::uint32_t>(c.epochs_done));
  put_u64(out, static_cast<std::uint64_t>(c.adam.step));
  for (float v : c.adam.m) put_f32(out, v);
  for (float v : c.adam.v) put_f32(out, v);
  put_u64(out, fnv1a64(out));
  return write_file_atomically(path, out);
}

Result<Checkpoint> read_checkpoint(const std::string& path, const TrainOptions& o) {
  Result<std::string> file = read_binary_file(path, kMaxCheckpointBytes);
  if (!file) return file.error();
  const std::string_view bytes = file.value();
  auto fail = [&path](const std::string& what) { return Error{path + ": checkpoint: " + what}; };
  if (bytes.size() < kMagic.size() + 8 || bytes.substr(0, kMagic.size()) != kMagic) {
    return fail("not a posetree encoder checkpoint (bad magic)");
  }
  if (fnv1a64(bytes.substr(0, bytes.size() - 8)) !=
      ByteReader(bytes.substr(bytes.size() - 8)).u64()) {
    return fail("checksum mismatch (truncated or corrupted)");
  }
  ByteReader r(bytes.substr(kMagic.size(), bytes.size() - kMagic.size() - 8));
  if (r.u32() != kVersion) return fail("unknown format version");
  const std::uint64_t opts_size = r.u64();
  if (r.failed() || opts_size > r.remaining()) return fail("truncated");
  const std::size_t opts_at = kMagic.size() + r.position();
  if (bytes.substr(opts_at, opts_size) != options_bytes(o)) {
    return fail(
        "written with other training options (seed, beta, epochs, batch, threads or "
        "learning rates); resume with the same ones or start afresh");
  }
  ByteReader rest(bytes.substr(opts_at + opts_size, bytes.size() - opts_at - opts_size - 8));
  const std::uint64_t model_size = rest.u64();
  if (rest.failed() || model_size > rest.remaining()) return fail("truncated");
  const std::size_t model_at = opts_at + opts_size + 8;
  Result<EncoderModel<float>> model = deserialize_model(bytes.substr(model_at, model_size), path);
  if (!model) return model.error();
  Checkpoint c;
  c.model = std::move(model.value());
  ByteReader tail(bytes.substr(model_at + model_size, bytes.size() - model_at - model_size - 8));
  c.epochs_done = static_cast<int>(tail.u32());
  c.adam.step = static_cast<std::int64_t>(tail.u64());
  const std::size_t n = c.model.params.size();
  if (tail.failed() || tail.remaining() != 8 * n) return fail("Adam state has the wrong size");
  c.adam.m.resize(n);
  c.adam.v.resize(n);
  for (float& v : c.adam.m) v = tail.f32();
  for (float& v : c.adam.v) v = tail.f32();
  if (c.epochs_done < 0 || c.epochs_done > training_rounds(o))
    return fail("epoch count out of range");
  return c;
}

}  // namespace posetree::encoder
