// What `train`, `encode` and `index` hand the encoder: presets (flags override) and clip spans.
#pragma once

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

// The encoder's view of a clip table: where each clip's frames start and how many there are.
inline std::vector<encoder::ClipSpan> clip_spans(const std::vector<ClipRecord>& clips) {
  std::vector<encoder::ClipSpan> spans;
  for (const ClipRecord& c : clips) spans.push_back({c.first_frame, c.frame_count});
  return spans;
}

}  // namespace posetree
