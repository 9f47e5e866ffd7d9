#include "posetree/encoder/rig_augmentation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

#include "posetree/core/skeleton16.h"
#include "posetree/encoder/seeded_random.h"

namespace posetree::encoder {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A standard normal by Box-Muller over the platform-independent generator.
double gaussian(SeededRandom& rng) {
  const double u = 1.0 - rng.uniform();  // in (0, 1]: the log stays finite
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * rng.uniform());
}

// One clip's rig: per bone (by its end joint), a turn and a length factor.
struct RigDraw {
  std::array<Eigen::Matrix3d, kJointCount> turn;
  std::array<double, kJointCount> scale;
};

RigDraw draw_rig(const RigAugmentation& a, SeededRandom& rng) {
  RigDraw d;
  const double sigma = a.rest_degrees * kPi / 180.0;
  for (int j = 0; j < kJointCount; ++j) {
    const Eigen::Vector3d w(gaussian(rng), gaussian(rng), gaussian(rng));
    const double angle = sigma * w.norm();
    d.turn[j] = angle > 0 ? Eigen::AngleAxisd(angle, w.normalized()).toRotationMatrix()
                          : Eigen::Matrix3d::Identity();
    d.scale[j] = std::clamp(1.0 + a.bone_length * gaussian(rng), 0.5, 1.5);
  }
  return d;
}

// Frame `src` rebuilt into `dst`: the root kept, each bone's vector turned and scaled, parents
// first (kJointParent lists them before their children).
void pose_with_rig(const float* src, const RigDraw& d, float* dst) {
  std::array<Eigen::Vector3d, kJointCount> p;
  p[0] = Eigen::Vector3d(src[0], src[1], src[2]);
  for (int j = 1; j < kJointCount; ++j) {
    const int q = kJointParent[j];
    const Eigen::Vector3d bone(src[3 * j] - src[3 * q], src[3 * j + 1] - src[3 * q + 1],
                               src[3 * j + 2] - src[3 * q + 2]);
    p[j] = p[q] + d.scale[j] * (d.turn[j] * bone);
  }
  for (int j = 0; j < kJointCount; ++j) {
    for (int k = 0; k < 3; ++k) dst[3 * j + k] = static_cast<float>(p[j][k]);
  }
}

}  // namespace

Status validate_rig_augmentation(const RigAugmentation& a) {
  if (!std::isfinite(a.rest_degrees) || a.rest_degrees < 0 || a.rest_degrees > kMaxRestDegrees) {
    return Error{"--augment-rest must be in 0..45 degrees"};
  }
  if (!std::isfinite(a.bone_length) || a.bone_length < 0 || a.bone_length > kMaxBoneLength) {
    return Error{"--augment-length must be in 0..0.5"};
  }
  return Ok{};
}

void augment_rigs(const float* poses, const std::vector<ClipSpan>& clips, const RigAugmentation& a,
                  std::uint64_t seed, int round, std::vector<float>& out) {
  const std::int64_t frames = clips.empty() ? 0 : clips.back().first + clips.back().count;
  out.resize(static_cast<std::size_t>(frames) * kPoseFloats);
  // Its own stream, apart from the segments' (epoch_segments) and the weights' (init_model).
  SeededRandom rng((seed ^ 0x5a17c0de5eedULL) * 0xd1342543de82ef95ULL +
                   static_cast<std::uint64_t>(round));
  for (const ClipSpan& clip : clips) {
    const RigDraw d = draw_rig(a, rng);
    for (std::int64_t f = clip.first; f < clip.first + clip.count; ++f) {
      pose_with_rig(poses + f * kPoseFloats, d, out.data() + f * kPoseFloats);
    }
  }
}

}  // namespace posetree::encoder
