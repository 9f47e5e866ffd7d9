// Acclaim ASF skeletons and AMC motions (the CMU database's original format).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "posetree/core/result.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

enum class AsfDof : std::uint8_t { kTx, kTy, kTz, kRx, kRy, kRz, kL };

// One bone: it starts at its parent's end and points along `direction` (global, at rest).
struct AsfBone {
  std::string name;
  int parent = -1;  // index into bones, -1 for the root
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  double length = 0;
  Eigen::Matrix3d axis = Eigen::Matrix3d::Identity();  // C: the bone's local frame at rest
  std::vector<AsfDof> dofs;                            // AMC value order = rotation sequence
};

struct AsfSkeleton {
  std::string path;
  double length_unit = 1;  // the ":units length" multiplier as written (CMU: 0.45)
  bool degrees = true;
  std::vector<AsfDof> root_order;  // AMC value order of the root = rotation sequence
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();
  Eigen::Matrix3d root_orientation = Eigen::Matrix3d::Identity();
  std::vector<AsfBone> bones;  // parents precede children
  // Index of the bone with this name, or -1 (names compare case-insensitively, as the spec says).
  int find_bone(std::string_view name) const;
};

// Limits against hostile files.
constexpr std::size_t kAsfMaxBones = 1024;

Result<AsfSkeleton> parse_asf(std::string_view text, const std::string& path);
Result<AsfSkeleton> read_asf(const std::string& path);

// AMC frames by forward kinematics; joints are "root", every bone's start (its name) and every
// leaf bone's end ("<bone>_end"). AMC files carry no rate: `fps` gives it (CMU: 120).
Result<RawClip> parse_amc(std::string_view text, const std::string& path, const AsfSkeleton& asf,
                          double fps);
Result<RawClip> read_amc(const std::string& path, const AsfSkeleton& asf, double fps);

}  // namespace posetree
