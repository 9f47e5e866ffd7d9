// The --augment-rest and --augment-length options that `train`, `index` and `posetree-eval
// encoder` share: rig noise while the encoder trains (README "Codes across rigs").
#pragma once

#include <CLI/CLI.hpp>

#include "posetree/encoder/rig_augmentation.h"

namespace posetree {

inline void add_rig_noise_options(CLI::App* cmd, encoder::RigAugmentation& noise) {
  cmd->add_option("--augment-rest", noise.rest_degrees,
                  "Rig noise while the encoder trains: each round turns each clip's bones, SD in "
                  "degrees (0: off; 5 for a library of mixed rigs)")
      ->check(CLI::Range(0.0, encoder::kMaxRestDegrees))
      ->capture_default_str();
  cmd->add_option("--augment-length", noise.bone_length,
                  "Rig noise while the encoder trains: each round scales each clip's bones, "
                  "relative SD (0: off; 0.05 with --augment-rest 5)")
      ->check(CLI::Range(0.0, encoder::kMaxBoneLength))
      ->capture_default_str();
}

}  // namespace posetree
