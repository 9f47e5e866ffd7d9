#include "posetree/core/frame_normalizer.h"

#include <cmath>

namespace posetree {

void normalize_frame(const double* in, const double* fallback, FacingState& facing, float* out48) {
  double out[kPoseFloats];
  out[0] = out[1] = out[2] = 0;
  for (int j = 1; j < kJointCount; ++j) {
    const int p = kJointParent[j];
    double d[3] = {in[3 * j] - in[3 * p], in[3 * j + 1] - in[3 * p + 1],
                   in[3 * j + 2] - in[3 * p + 2]};
    double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(n > 1e-12)) {
      for (int k = 0; k < 3; ++k) d[k] = fallback[3 * j + k] - fallback[3 * p + k];
      n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    for (int k = 0; k < 3; ++k) out[3 * j + k] = out[3 * p + k] + kStandardBoneLength[j] * d[k] / n;
  }
  // Facing: rotate about Y so that the horizontal part of r_hip -> l_hip points along +x.
  const auto horizontal = [&](int left, int right, double& x, double& z) {
    x = out[3 * left] - out[3 * right];
    z = out[3 * left + 2] - out[3 * right + 2];
    return std::hypot(x, z);
  };
  double hx = 0;
  double hz = 0;
  double r = horizontal(kLHip, kRHip, hx, hz);
  if (r < 1e-9) r = horizontal(kLShoulder, kRShoulder, hx, hz);
  if (r >= 1e-9) {
    facing.cos = hx / r;
    facing.sin = hz / r;
  }
  const double c = facing.cos;
  const double s = facing.sin;
  for (int j = 0; j < kJointCount; ++j) {
    const double x = out[3 * j];
    const double z = out[3 * j + 2];
    out48[3 * j] = static_cast<float>(c * x + s * z);
    out48[3 * j + 1] = static_cast<float>(out[3 * j + 1]);
    out48[3 * j + 2] = static_cast<float>(-s * x + c * z);
  }
}

}  // namespace posetree
