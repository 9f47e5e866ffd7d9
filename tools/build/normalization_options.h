// The --normalize and --rest options that `import` and `index` share.
#pragma once

#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "posetree/import/rest_retarget.h"

namespace posetree {

inline void add_normalization_options(CLI::App* cmd, Normalization& normalization, RestPose& rest) {
  static const std::map<std::string, Normalization> kModes = {
      {"retarget", Normalization::kRetarget},
      {"rest", Normalization::kRest},
      {"directions", Normalization::kDirections}};
  static const std::map<std::string, RestPose> kRests = {{"bind", RestPose::kBind},
                                                         {"first-frame", RestPose::kFirstFrame}};
  cmd->add_option("--normalize", normalization,
                  "directions (default): every source bone's direction; retarget: hips, "
                  "shoulders, head and hands placed through the rig's rest pose, the two-bone "
                  "chains (legs, arms, trunk) by their reach; rest: every bone through the rest "
                  "pose onto the T-pose")
      ->transform(CLI::CheckedTransformer(kModes, CLI::ignore_case));
  cmd->add_option("--rest", rest,
                  "The rig's rest pose for retargeting: bind (BVH OFFSETs, ASF, FBX/glTF bind "
                  "pose; default) or first-frame (the file's first frame, e.g. an added T-pose)")
      ->transform(CLI::CheckedTransformer(kRests, CLI::ignore_case));
}

}  // namespace posetree
