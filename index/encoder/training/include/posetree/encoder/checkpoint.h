// A training checkpoint: the model, Adam's state, the epochs done, and the options that must
// match for a resume to continue the same run.
#pragma once

#include <string>

#include "posetree/encoder/adam.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/trainer.h"

namespace posetree::encoder {

struct Checkpoint {
  EncoderModel<float> model;
  AdamState adam;
  int epochs_done = 0;
};

// Atomic write (magic "PTENCCKP", version, options, the model's bytes, moments, checksum).
Status write_checkpoint(const std::string& path, const Checkpoint& checkpoint,
                        const TrainOptions& options);

// Reads a checkpoint and refuses one written with other options (seed, beta, epochs, ...).
Result<Checkpoint> read_checkpoint(const std::string& path, const TrainOptions& options);

}  // namespace posetree::encoder
