#include "posetree/core/posed_skeleton.h"

namespace posetree {

void pose_standard_skeleton(const std::array<Eigen::Matrix3d, kJointCount>& rotations,
                            const Eigen::Vector3d& root, double* out48) {
  for (int k = 0; k < 3; ++k) out48[k] = root[k];
  for (int j = 1; j < kJointCount; ++j) {
    const int p = kJointParent[j];
    const Eigen::Vector3d t(kTPoseDirection[j][0], kTPoseDirection[j][1], kTPoseDirection[j][2]);
    const Eigen::Vector3d d = rotations[j] * (t.normalized() * kStandardBoneLength[j]);
    for (int k = 0; k < 3; ++k) out48[3 * j + k] = out48[3 * p + k] + d[k];
  }
}

std::array<double, kPoseFloats> standard_tpose() {
  std::array<Eigen::Matrix3d, kJointCount> identity;
  identity.fill(Eigen::Matrix3d::Identity());
  std::array<double, kPoseFloats> out{};
  pose_standard_skeleton(identity, Eigen::Vector3d::Zero(), out.data());
  return out;
}

}  // namespace posetree
