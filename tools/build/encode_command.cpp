#include "encode_command.h"

#include <cstdio>
#include <memory>

#include "posetree/core/npy.h"
#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/model_file.h"
#include "posetree/encoder/presets.h"

namespace posetree {
namespace {

struct EncodeArgs {
  std::string model;
  std::string poses;
  std::string clips;
  std::string out;
  int threads = 2;
};

int fail(const Error& e) {
  std::fprintf(stderr, "error: %s\n", e.message.c_str());
  return 1;
}

int run_encode(const EncodeArgs& a) {
  const Stopwatch clock;
  Result<encoder::EncoderModel<float>> model = encoder::read_model(a.model);
  if (!model) return fail(model.error());
  Result<PoseSet> set = read_pose_set(a.poses, a.clips);
  if (!set) return fail(set.error());
  const PoseSet& s = set.value();
  const std::vector<encoder::ClipSpan> spans = clip_spans(s.clips);
  const Stopwatch encode_clock;
  Result<std::vector<float>> codes = encoder::encode_frames(
      model.value(), s.poses.data(), s.frame_count(), kPoseFloats, spans, a.threads);
  if (!codes) return fail(Error{a.model + ": " + codes.error().message});
  const double encode_seconds = encode_clock.seconds();
  const int dim = model.value().config.code_dim;
  Status written = write_npy_f32(a.out, {s.frame_count(), dim}, codes.value().data());
  if (!written) return fail(written.error());
  std::printf("wrote %s (%lld x %d float32) in %.2f s (encoding %.2f s, %.0f frames/s)\n",
              a.out.c_str(), static_cast<long long>(s.frame_count()), dim, clock.seconds(),
              encode_seconds, s.frame_count() / std::max(encode_seconds, 1e-9));
  return 0;
}

}  // namespace

void add_encode_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EncodeArgs>();
  CLI::App* cmd = app.add_subcommand("encode", "Code every frame with a trained encoder");
  cmd->add_option("--model", args->model, "Model from train")->required();
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--clips", args->clips, "Clip table (CSV)")->required();
  cmd->add_option("--out", args->out, "Write the codes here (N x 128 float32 .npy)")->required();
  cmd->add_option("--threads", args->threads, "Threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->callback([args, &exit_code]() { exit_code = run_encode(*args); });
}

}  // namespace posetree
