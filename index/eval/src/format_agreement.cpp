#include "posetree/eval/format_agreement.h"

#include <algorithm>
#include <cmath>

namespace posetree {
namespace {

double angle_degrees(const float* a, const float* b, int j) {
  const int p = kJointParent[j];
  double dot = 0, na = 0, nb = 0;
  for (int k = 0; k < 3; ++k) {
    const double u = a[3 * j + k] - a[3 * p + k];
    const double v = b[3 * j + k] - b[3 * p + k];
    dot += u * v;
    na += u * u;
    nb += v * v;
  }
  const double c = dot / std::sqrt(std::max(na * nb, 1e-300));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
}

}  // namespace

FormatAgreement compare_poses(const std::vector<float>& a, const std::vector<float>& b) {
  FormatAgreement r;
  r.frames_a = a.size() / kPoseFloats;
  r.frames_b = b.size() / kPoseFloats;
  r.frames = std::min(r.frames_a, r.frames_b);
  if (r.frames == 0) return r;
  std::array<std::vector<double>, kJointCount> angles;
  double total = 0;
  for (std::size_t f = 0; f < r.frames; ++f) {
    const float* p = &a[f * kPoseFloats];
    const float* q = &b[f * kPoseFloats];
    for (int j = 0; j < kJointCount; ++j) {
      const double d = std::sqrt(std::pow(double(p[3 * j]) - q[3 * j], 2) +
                                 std::pow(double(p[3 * j + 1]) - q[3 * j + 1], 2) +
                                 std::pow(double(p[3 * j + 2]) - q[3 * j + 2], 2));
      r.joints[j].mean += d;
      r.joints[j].max = std::max(r.joints[j].max, d);
      total += d;
      r.max = std::max(r.max, d);
      if (j > 0) angles[j].push_back(angle_degrees(p, q, j));
    }
  }
  const double n = static_cast<double>(r.frames);
  for (int j = 0; j < kJointCount; ++j) r.joints[j].mean /= n;
  r.mean = total / (n * kJointCount);
  for (int j = 1; j < kJointCount; ++j) {
    std::vector<double>& v = angles[j];
    double sum = 0;
    for (double x : v) sum += x;
    r.bones[j].mean = sum / n;
    r.bones[j].max = *std::max_element(v.begin(), v.end());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    r.bones[j].median = v[v.size() / 2];
  }
  return r;
}

}  // namespace posetree
