// Which source joint stands for each of the 16 joints: built-in maps, auto-detection, map files.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

// Source joint names for the 16 joints, in kJointNames order.
struct JointNames {
  std::string origin;  // where the names came from: a built-in map's name or a file path
  std::array<std::string, kJointCount> names;
  std::vector<std::string> signature;  // other joints a skeleton must have for a built-in map
};

// A map resolved against one clip's skeleton.
struct JointMap {
  std::string origin;  // "CMU ASF", "CMU Motionbuilder BVH", "CMU Daz BVH", "auto", or a file
  std::array<int, kJointCount> index{};  // joint index in the RawClip
};

// The built-in maps, for the three skeletons of the CMU data.
const std::array<JointNames, 3>& builtin_joint_maps();

// Reads a user map file: lines "l_knee = LeftLeg", '#' comments; all 16 joints required.
Result<JointNames> read_joint_map_file(const std::string& path);
Result<JointNames> parse_joint_map(std::string_view text, const std::string& path);

// The user's map if given; else the first built-in map whose names all exist; else
// auto-detection by common joint names. Errors list the joints that could not be placed.
Result<JointMap> resolve_joint_map(const RawClip& clip, const std::optional<JointNames>& user);

// Auto-detection alone (exposed for tests).
Result<JointMap> detect_joint_map(const RawClip& clip);

}  // namespace posetree
