// The standard skeleton posed by one rotation per bone, each relative to the T-pose (retargeting's
// last step; the rotations come from a source rig's joints relative to its own rest pose).
#pragma once

#include <array>

#include <Eigen/Core>

#include "posetree/core/skeleton16.h"

namespace posetree {

// Joint positions (48 doubles): `root` plus, walking the bones from the root, each bone's standard
// length along rotations[j] applied to its T-pose direction (rotations[0] is unused).
void pose_standard_skeleton(const std::array<Eigen::Matrix3d, kJointCount>& rotations,
                            const Eigen::Vector3d& root, double* out48);

// The T-pose itself, with the root at the origin.
std::array<double, kPoseFloats> standard_tpose();

}  // namespace posetree
