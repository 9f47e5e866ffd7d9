// What `train`, `encode` and `index` hand the encoder: presets (flags override) and clip spans.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/encoder/segments.h"
#include "posetree/encoder/trainer.h"

namespace posetree {

inline encoder::TrainOptions encoder_preset(const std::string& preset) {
  encoder::TrainOptions o;
  if (preset == "quick") {
    o.config.hidden = 64;
    o.config.decoder_width = 128;
    o.epochs = 60;
    o.batch_segments = 4;
  } else {
    o.config.hidden = 128;
    o.config.decoder_width = 256;
    o.epochs = 200;
    o.batch_segments = 16;
  }
  return o;
}

// The most segment-steps a preset's training costs on any library, once its epochs would cost
// more (the sample stays below and trains by epochs; all of ../shared/data would take 13,900 by
// the quick preset's 60 epochs and trains on 4,096, which ranks held-out windows as well:
// README, "A budget instead of epochs"; 10^6 frames would take 1.25 M segment-steps by the
// default preset's 200 epochs).
inline std::int64_t training_cap(const std::string& preset) {
  return preset == "quick" ? 4096 : 32768;
}

// An explicit budget (> 0) wins; otherwise the preset's cap applies unless epochs were given.
// Returns whether training runs on a budget.
inline bool apply_training_budget(const std::vector<encoder::ClipSpan>& clips,
                                  const std::string& preset, std::int64_t budget, bool epochs_given,
                                  encoder::TrainOptions& o) {
  if (budget > 0) {
    o.budget_segments = budget;
    return true;
  }
  return !epochs_given && encoder::cap_training(clips, training_cap(preset), o);
}

// The encoder's view of a clip table: where each clip's frames start and how many there are.
inline std::vector<encoder::ClipSpan> clip_spans(const std::vector<ClipRecord>& clips) {
  std::vector<encoder::ClipSpan> spans;
  for (const ClipRecord& c : clips) spans.push_back({c.first_frame, c.frame_count});
  return spans;
}

}  // namespace posetree
