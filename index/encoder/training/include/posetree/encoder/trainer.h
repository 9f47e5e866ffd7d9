// Training the encoder on the CPU: seeded segments and batches, Adam, the seed's learning-rate
// schedule, several threads, per-epoch progress and resumable checkpoints.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/encoder/isa.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/rig_augmentation.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

struct TrainOptions {
  EncoderConfig config;
  double beta = 1.0;  // weight of the smoothness term; 0 is the seed's ablation
  int epochs = 100;
  std::uint64_t seed = 1;
  int batch_segments = 32;  // segments per Adam step
  int threads = 2;
  double lr_start = 1e-3;       // held for the first 10% of epochs (seed: 1000 of 10000) ...
  double lr_end = 1e-4;         // ... then linear down to this at 80% (seed: epoch 8000)
  double clip_norm = 5.0;       // global gradient-norm clip; 0 disables
  std::string checkpoint_path;  // empty: no checkpoints
  int checkpoint_every = 10;    // epochs between checkpoints (and always after the last)
  bool resume = false;          // continue from checkpoint_path when it exists
  // > 0: train on this many segments, each drawn at a seeded random frame of the whole library
  // (clips weighted by length), in rounds of round_segments that stand for epochs (learning-rate
  // schedule, progress, checkpoints); `epochs` is then ignored. The cost no longer grows with the
  // library: segments x (segment + 2 x context) frames, whatever its size.
  std::int64_t budget_segments = 0;
  int round_segments = 256;
  // Off by default: each round poses every clip as by another rig (rig_augmentation.h).
  RigAugmentation augmentation;
  // The kernels' instruction set; a run repeats bit for bit only on the same one.
  Isa isa = selected_isa();
};

// Segments one epoch over `clips` trains on (cut as in training), and the whole run's total.
std::int64_t segments_per_epoch(const std::vector<ClipSpan>& clips, const TrainOptions& options);
std::int64_t segment_steps(const std::vector<ClipSpan>& clips, const TrainOptions& options);

// What epoch (or budget round) `epoch` trains on: every segment of every clip with seeded
// per-clip phases in seeded order, or the round's share of the budget drawn across the library.
std::vector<Segment> epoch_segments(const std::vector<ClipSpan>& clips, const TrainOptions& options,
                                    int epoch);

// The rounds (epochs) a run has: `epochs`, or the budget's rounds when it has one.
int training_rounds(const TrainOptions& options);

// Switches `options` to a budget of `cap` segments where epochs over `clips` would train on more,
// so a library of any size trains at a bounded cost; smaller libraries train exactly as before.
// Returns whether it switched.
bool cap_training(const std::vector<ClipSpan>& clips, std::int64_t cap, TrainOptions& options);

// Refuses bad option values, naming the option.
Status validate_train_options(const TrainOptions& options);

struct EpochReport {
  int epoch = 0;  // 1-based
  int epochs = 0;
  int steps = 0;
  double reconstruction = 0;  // mean over the epoch's steps
  double smoothness = 0;
  double loss = 0;
  double lr = 0;
  double seconds = 0;
};

// The learning rate of `epoch` (0-based) out of training_rounds(options).
double learning_rate(const TrainOptions& options, int epoch);

// Trains on `frames` poses (input_dim floats each) tiled by `clips`; `progress` sees every epoch.
Result<EncoderModel<float>> train_encoder(const float* poses, std::int64_t frames,
                                          const std::vector<ClipSpan>& clips,
                                          const TrainOptions& options,
                                          const std::function<void(const EpochReport&)>& progress);

}  // namespace posetree::encoder
