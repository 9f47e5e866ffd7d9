#include "posetree/encoder/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "posetree/core/skeleton16.h"
#include "posetree/encoder/adam.h"
#include "posetree/encoder/checkpoint.h"
#include "posetree/encoder/seeded_random.h"
#include "posetree/encoder/step_gradient.h"

namespace posetree::encoder {
namespace {

// Per-feature mean and one pooled standard deviation of the training poses.
void set_normalization(EncoderModel<float>& m, const float* poses, std::int64_t frames) {
  const int D = m.config.input_dim;
  std::vector<double> sum(D, 0.0), sq(D, 0.0);
  for (std::int64_t f = 0; f < frames; ++f) {
    for (int d = 0; d < D; ++d) sum[d] += poses[f * D + d];
  }
  double var = 0;
  for (int d = 0; d < D; ++d) m.input_mean[d] = static_cast<float>(sum[d] / frames);
  for (std::int64_t f = 0; f < frames; ++f) {
    for (int d = 0; d < D; ++d) {
      const double e = poses[f * D + d] - m.input_mean[d];
      var += e * e;
    }
  }
  m.input_scale = static_cast<float>(std::max(std::sqrt(var / (frames * D)), 1e-6));
}

// A budget round's segments: each codes up to `segment` frames around a frame drawn uniformly
// from the whole library (so clips count by their length), with context inside its clip.
std::vector<Segment> sampled_segments(const std::vector<ClipSpan>& clips, const TrainOptions& o,
                                      int round, SeededRandom& rng) {
  const std::int64_t done = static_cast<std::int64_t>(round) * o.round_segments;
  const std::int64_t count = std::min<std::int64_t>(o.round_segments, o.budget_segments - done);
  const std::int64_t frames = clips.back().first + clips.back().count;
  const std::int64_t segment = o.config.segment;
  std::vector<Segment> segs;
  segs.reserve(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < count; ++k) {
    const auto f = static_cast<std::int64_t>(rng.below(static_cast<std::uint64_t>(frames)));
    const auto it = std::upper_bound(clips.begin(), clips.end(), f,
                                     [](std::int64_t v, const ClipSpan& c) { return v < c.first; });
    const ClipSpan& clip = *(it - 1);
    const std::int64_t end = clip.first + clip.count;
    // The coded stretch holds f at a random place, moved inside the clip where it would stick out.
    std::int64_t begin =
        f - static_cast<std::int64_t>(rng.below(static_cast<std::uint64_t>(segment)));
    begin = std::max(clip.first, std::min(begin, end - segment));
    Segment s;
    s.code_begin = begin;
    s.code_end = std::min(end, begin + segment);
    s.input_begin = std::max(clip.first, s.code_begin - o.config.context);
    s.input_end = std::min(end, s.code_end + o.config.context);
    s.clip = static_cast<int>(it - 1 - clips.begin());
    segs.push_back(s);
  }
  return segs;
}

}  // namespace

std::vector<Segment> epoch_segments(const std::vector<ClipSpan>& clips, const TrainOptions& o,
                                    int epoch) {
  SeededRandom rng(o.seed * 0x9e3779b97f4a7c15ULL + static_cast<std::uint64_t>(epoch) + 1);
  if (o.budget_segments > 0) return sampled_segments(clips, o, epoch, rng);
  std::vector<int> phases(clips.size());
  for (int& p : phases) p = static_cast<int>(rng.below(o.config.segment));
  std::vector<Segment> segs = cut_segments(clips, o.config.segment, o.config.context, phases);
  for (std::size_t k = segs.size(); k > 1; --k) std::swap(segs[k - 1], segs[rng.below(k)]);
  return segs;
}

namespace {

// One Adam step over segs[0..count): the threads split the segments, their gradients are summed
// in a fixed order so the result does not depend on timing.
LossValue train_step(EncoderModel<float>& model, const float* poses,
                     const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                     const TrainOptions& o, double lr, std::vector<GradientWorkspace>& ws,
                     std::vector<std::vector<float>>& grads, AdamState& adam) {
  const StepCounts counts = count_step(segs, count, model.config.output_dim());
  const int n = std::min<int>(o.threads, count);
  std::vector<LossValue> losses(n);
  std::vector<std::thread> workers;
  for (int w = 0; w < n; ++w) {
    workers.emplace_back([&, w]() {
      std::fill(grads[w].begin(), grads[w].end(), 0.0f);
      const int begin = count * w / n;
      const int end = count * (w + 1) / n;
      losses[w] = step_gradient(model, poses, clips, segs + begin, end - begin, counts, o.beta,
                                grads[w], ws[w]);
    });
  }
  for (std::thread& t : workers) t.join();
  LossValue total;
  for (int w = 0; w < n; ++w) {
    if (w > 0) {
      for (std::size_t k = 0; k < grads[0].size(); ++k) grads[0][k] += grads[w][k];
    }
    total.reconstruction += losses[w].reconstruction;
    total.smoothness += losses[w].smoothness;
  }
  double norm = 0;
  for (float g : grads[0]) norm += static_cast<double>(g) * g;
  norm = std::sqrt(norm);
  if (o.clip_norm > 0 && norm > o.clip_norm) {
    const float scale = static_cast<float>(o.clip_norm / norm);
    for (float& g : grads[0]) g *= scale;
  }
  adam_step(model.params, grads[0], lr, adam);
  return total;
}

}  // namespace

Status validate_train_options(const TrainOptions& o) {
  Status config = validate_config(o.config);
  if (!config) return config;
  if (!(o.beta >= 0) || !std::isfinite(o.beta)) return Error{"--beta must be a finite number >= 0"};
  if (o.epochs < 1) return Error{"--epochs must be at least 1"};
  if (o.batch_segments < 1) return Error{"--batch must be at least 1"};
  if (o.threads < 1 || o.threads > 256) return Error{"--threads must be in 1..256"};
  if (!(o.lr_start > 0) || !(o.lr_end > 0)) return Error{"learning rates must be positive"};
  if (o.checkpoint_every < 1) return Error{"--checkpoint-every must be at least 1"};
  if (o.budget_segments < 0) return Error{"--budget-segments must be at least 0"};
  if (o.round_segments < 1) return Error{"the budget's round must be at least one segment"};
  Status augmentation = validate_rig_augmentation(o.augmentation);
  if (!augmentation) return augmentation;
  if (o.augmentation.enabled() && o.config.input_dim != kPoseFloats) {
    return Error{"rig augmentation needs 16-joint poses (input_dim 48)"};
  }
  return Ok{};
}

int training_rounds(const TrainOptions& o) {
  if (o.budget_segments <= 0) return o.epochs;
  return static_cast<int>((o.budget_segments + o.round_segments - 1) / o.round_segments);
}

std::int64_t segments_per_epoch(const std::vector<ClipSpan>& clips, const TrainOptions& o) {
  return static_cast<std::int64_t>(cut_segments(clips, o.config.segment, o.config.context).size());
}

std::int64_t segment_steps(const std::vector<ClipSpan>& clips, const TrainOptions& o) {
  if (o.budget_segments > 0) return o.budget_segments;
  return segments_per_epoch(clips, o) * o.epochs;
}

bool cap_training(const std::vector<ClipSpan>& clips, std::int64_t cap, TrainOptions& o) {
  if (cap <= 0 || o.budget_segments > 0 || segment_steps(clips, o) <= cap) return false;
  o.budget_segments = cap;
  return true;
}

double learning_rate(const TrainOptions& o, int epoch) {
  const double frac = static_cast<double>(epoch) / training_rounds(o);
  if (frac <= 0.1) return o.lr_start;
  if (frac >= 0.8) return o.lr_end;
  return o.lr_start + (o.lr_end - o.lr_start) * (frac - 0.1) / 0.7;
}

Result<EncoderModel<float>> train_encoder(const float* poses, std::int64_t frames,
                                          const std::vector<ClipSpan>& clips, const TrainOptions& o,
                                          const std::function<void(const EpochReport&)>& progress) {
  Status valid = validate_train_options(o);
  if (!valid) return valid.error();
  if (frames < 2) return Error{"training needs at least two frames"};
  if (clips.empty()) return Error{"training needs at least one clip"};
  const int rounds = training_rounds(o);
  Checkpoint state;
  const bool resuming =
      o.resume && !o.checkpoint_path.empty() && std::filesystem::exists(o.checkpoint_path);
  if (resuming) {
    Result<Checkpoint> loaded = read_checkpoint(o.checkpoint_path, o);
    if (!loaded) return loaded.error();
    state = std::move(loaded.value());
    if (make_layout(state.model.config).total != make_layout(o.config).total ||
        state.model.config.hidden != o.config.hidden ||
        state.model.config.segment != o.config.segment) {
      return Error{o.checkpoint_path + ": checkpoint: its model has another shape than asked for"};
    }
  } else {
    state.model = init_model<float>(o.config, o.seed);
    set_normalization(state.model, poses, frames);
    state.adam = make_adam_state(state.model.params.size());
  }
  std::vector<GradientWorkspace> ws;
  for (int w = 0; w < o.threads; ++w) ws.emplace_back(o.isa);
  std::vector<std::vector<float>> grads(o.threads, std::vector<float>(state.model.params.size()));
  std::vector<float> augmented;
  for (int epoch = state.epochs_done; epoch < rounds; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<Segment> segs = epoch_segments(clips, o, epoch);
    // The round's rigs depend on (seed, round) only, so a resumed run draws the same ones.
    const float* round_poses = poses;
    if (o.augmentation.enabled()) {
      augment_rigs(poses, clips, o.augmentation, o.seed, epoch, augmented);
      round_poses = augmented.data();
    }
    EpochReport report;
    report.epoch = epoch + 1;
    report.epochs = rounds;
    report.lr = learning_rate(o, epoch);
    for (std::size_t first = 0; first < segs.size(); first += o.batch_segments) {
      const int count =
          static_cast<int>(std::min<std::size_t>(o.batch_segments, segs.size() - first));
      const LossValue loss = train_step(state.model, round_poses, clips, segs.data() + first, count,
                                        o, report.lr, ws, grads, state.adam);
      report.reconstruction += loss.reconstruction;
      report.smoothness += loss.smoothness;
      report.steps += 1;
    }
    report.reconstruction /= report.steps;
    report.smoothness /= report.steps;
    report.loss = report.reconstruction + o.beta * report.smoothness;
    if (!std::isfinite(report.loss)) {
      return Error{"training diverged at epoch " + std::to_string(epoch + 1) +
                   " (loss is not finite)"};
    }
    state.epochs_done = epoch + 1;
    if (!o.checkpoint_path.empty() &&
        (state.epochs_done % o.checkpoint_every == 0 || state.epochs_done == rounds)) {
      Status saved = write_checkpoint(o.checkpoint_path, state, o);
      if (!saved) return saved.error();
    }
    report.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) progress(report);
  }
  return std::move(state.model);
}

}  // namespace posetree::encoder
