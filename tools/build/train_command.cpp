#include "train_command.h"

#include <cstdio>
#include <memory>
#include <optional>

#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/encoder/model_file.h"
#include "posetree/encoder/presets.h"
#include "posetree/encoder/trainer.h"
#include "rig_noise_options.h"

namespace posetree {
namespace {

struct TrainArgs {
  std::string poses;
  std::string clips;
  std::string model;
  std::string preset = "default";
  std::string checkpoint;
  std::optional<int> hidden;
  std::optional<int> decoder_width;
  std::optional<int> epochs;
  std::optional<int> batch;
  long long budget_segments = 0;
  double beta = 1.0;
  std::uint64_t seed = 1;
  int threads = 2;
  int checkpoint_every = 10;
  bool resume = false;
  encoder::RigAugmentation augmentation;
};

int run_train(const TrainArgs& a) {
  const Stopwatch clock;
  encoder::TrainOptions o = encoder_preset(a.preset);
  if (a.hidden) o.config.hidden = *a.hidden;
  if (a.decoder_width) o.config.decoder_width = *a.decoder_width;
  if (a.epochs) o.epochs = *a.epochs;
  if (a.batch) o.batch_segments = *a.batch;
  o.beta = a.beta;
  o.seed = a.seed;
  o.threads = a.threads;
  o.checkpoint_path = a.checkpoint.empty() ? a.model + ".ckpt" : a.checkpoint;
  o.checkpoint_every = a.checkpoint_every;
  o.resume = a.resume;
  o.augmentation = a.augmentation;
  Result<PoseSet> set = read_pose_set(a.poses, a.clips);
  if (!set) {
    std::fprintf(stderr, "error: %s\n", set.error().message.c_str());
    return 1;
  }
  const PoseSet& s = set.value();
  apply_training_budget(clip_spans(s.clips), a.preset, a.budget_segments, a.epochs.has_value(), o);
  const std::string length = o.budget_segments > 0
                                 ? std::to_string(o.budget_segments) + " segments drawn across it"
                                 : std::to_string(o.epochs) + " epochs";
  std::fprintf(stderr,
               "training on %lld frames of %zu clips: hidden %d, decoder %d, beta %g, %s, "
               "%d segments a step, seed %llu, %d threads, %s kernels\n",
               static_cast<long long>(s.frame_count()), s.clips.size(), o.config.hidden,
               o.config.decoder_width, o.beta, length.c_str(), o.batch_segments,
               static_cast<unsigned long long>(o.seed), o.threads, encoder::isa_name(o.isa));
  if (o.augmentation.enabled()) {
    std::fprintf(stderr, "rig noise each round: bone turns SD %g degrees, bone lengths SD %g\n",
                 o.augmentation.rest_degrees, o.augmentation.bone_length);
  }
  Result<encoder::EncoderModel<float>> model = encoder::train_encoder(
      s.poses.data(), s.frame_count(), clip_spans(s.clips), o, [](const encoder::EpochReport& r) {
        std::fprintf(stderr,
                     "epoch %d/%d: loss %.5f (reconstruction %.5f, smoothness %.5f), lr %.2e, "
                     "%d steps, %.2f s\n",
                     r.epoch, r.epochs, r.loss, r.reconstruction, r.smoothness, r.lr, r.steps,
                     r.seconds);
      });
  if (!model) {
    std::fprintf(stderr, "error: %s\n", model.error().message.c_str());
    return 1;
  }
  Status written = encoder::write_model(a.model, model.value());
  if (!written) {
    std::fprintf(stderr, "error: %s\n", written.error().message.c_str());
    return 1;
  }
  std::printf("wrote %s (%lld weights) in %.1f s, peak memory %.0f MiB\n", a.model.c_str(),
              static_cast<long long>(model.value().params.size()), clock.seconds(), peak_rss_mib());
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd =
      app.add_subcommand("train", "Train the pose-context encoder (biLSTM auto-encoder)");
  cmd->add_option("--poses", args->poses, "Poses from import (N x 16 x 3 float32 .npy)")
      ->required();
  cmd->add_option("--clips", args->clips, "Clip table from import (CSV)")->required();
  cmd->add_option("--model", args->model, "Write the trained model here")->required();
  cmd->add_option("--preset", args->preset, "quick (sample build) or default")
      ->check(CLI::IsMember({"quick", "default"}))
      ->capture_default_str();
  cmd->add_option("--hidden", args->hidden, "LSTM units per direction (preset: 64 quick, 128)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--decoder-width", args->decoder_width, "Units of each decoder hidden layer")
      ->check(CLI::Range(1, 8192));
  cmd->add_option("--beta", args->beta, "Weight of the smoothness term (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--epochs", args->epochs, "Epochs (preset: 60 quick, 200)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--budget-segments", args->budget_segments,
                  "Segment-steps drawn across the library instead of epochs (default: epochs, "
                  "capped at 4096 quick / 32768 default)")
      ->check(CLI::Range(1LL, 1LL << 40));
  cmd->add_option("--batch", args->batch, "Segments per Adam step (preset: 4 quick, 16)")
      ->check(CLI::Range(1, 100000));
  add_rig_noise_options(cmd, args->augmentation);
  cmd->add_option("--seed", args->seed, "Seed of weights, segment phases and order")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--checkpoint", args->checkpoint, "Checkpoint file (default: MODEL.ckpt)");
  cmd->add_option("--checkpoint-every", args->checkpoint_every, "Epochs between checkpoints")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--resume", args->resume, "Continue from the checkpoint when it exists");
  cmd->callback([args, &exit_code]() { exit_code = run_train(*args); });
}

}  // namespace posetree
