// The encoder's training presets, shared by `train` and `index`; flags override their fields.
#pragma once

#include <string>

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

}  // namespace posetree
