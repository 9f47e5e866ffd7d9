// Euler-angle rotation matrices as the BVH and ASF conventions build them.
#pragma once

#include <Eigen/Core>

namespace posetree {

// Rotation by `radians` about axis 0 (x), 1 (y) or 2 (z).
Eigen::Matrix3d axis_rotation(int axis, double radians);

constexpr double kDegreesToRadians = 3.14159265358979323846 / 180.0;

}  // namespace posetree
