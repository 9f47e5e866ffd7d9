// How closely two normalized readings of the same take agree: per joint (distance) and per bone
// (angle), over their common frames. For checking a new rig or format against a known one.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "posetree/core/skeleton16.h"

namespace posetree {

// Distances in metres, angles in degrees.
struct JointAgreement {
  double mean = 0;
  double max = 0;
};
struct BoneAgreement {
  double median = 0;
  double mean = 0;
  double max = 0;
};

struct FormatAgreement {
  std::size_t frames_a = 0, frames_b = 0, frames = 0;  // frames compared: the common prefix
  std::array<JointAgreement, kJointCount> joints;      // the root is 0 by normalization
  std::array<BoneAgreement, kJointCount> bones;        // by the bone's end joint; 0 unused
  double mean = 0;                                     // over every joint of every frame
  double max = 0;
};

// Compares frames x 16 x 3 pose arrays frame by frame.
FormatAgreement compare_poses(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace posetree
