#include "posetree/tree/pose_features.h"

#include <algorithm>
#include <cmath>

namespace posetree {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kCoordinateScale = 1.0;  // metres: the standard skeleton spans about 1.7 m
constexpr double kDistanceScale = 1.8;    // no two joints of the standard skeleton are farther

struct Plane {
  int a, b, c;  // the plane through joints a, b, c, normal (b - a) x (c - a)
};

// Frontal planes of the torso never degenerate; an arm or leg plane does when the limb is straight.
constexpr Plane kLowerTorso = {kLHip, kRHip, kNeck};
constexpr Plane kUpperTorso = {kLShoulder, kRShoulder, kRoot};
constexpr Plane kLeftArm = {kLShoulder, kLElbow, kLWrist};
constexpr Plane kRightArm = {kRShoulder, kRElbow, kRWrist};
constexpr Plane kLeftLeg = {kLHip, kLKnee, kLAnkle};
constexpr Plane kRightLeg = {kRHip, kRKnee, kRAnkle};

struct BonePlane {
  int bone;  // the bone ending at this joint
  Plane plane;
};

// Limbs and head against both torso planes, forearms and shins against the other limb's plane.
constexpr BonePlane kBonePlanes[] = {
    {kLElbow, kLowerTorso}, {kLWrist, kLowerTorso}, {kRElbow, kLowerTorso}, {kRWrist, kLowerTorso},
    {kLKnee, kLowerTorso},  {kLAnkle, kLowerTorso}, {kRKnee, kLowerTorso},  {kRAnkle, kLowerTorso},
    {kHead, kLowerTorso},   {kLElbow, kUpperTorso}, {kLWrist, kUpperTorso}, {kRElbow, kUpperTorso},
    {kRWrist, kUpperTorso}, {kLKnee, kUpperTorso},  {kLAnkle, kUpperTorso}, {kRKnee, kUpperTorso},
    {kRAnkle, kUpperTorso}, {kHead, kUpperTorso},   {kLWrist, kRightArm},   {kRWrist, kLeftArm},
    {kLAnkle, kRightLeg},   {kRAnkle, kLeftLeg},
};
constexpr int kBonePlaneCount = sizeof(kBonePlanes) / sizeof(kBonePlanes[0]);

struct Vec {
  double x, y, z;
};
Vec joint(const float* p, int j) {
  return {p[3 * j], p[3 * j + 1], p[3 * j + 2]};
}
Vec sub(Vec a, Vec b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
double dot(Vec a, Vec b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
Vec cross(Vec a, Vec b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double norm(Vec a) {
  return std::sqrt(dot(a, a));
}
Vec bone(const float* p, int j) {
  return sub(joint(p, j), joint(p, kJointParent[j]));
}

}  // namespace

int feature_dimension(FeatureType type) {
  switch (type) {
    case FeatureType::kCoordinates:
      return kPoseFloats;
    case FeatureType::kJ2JD:
      return kJointCount * (kJointCount - 1) / 2;
    case FeatureType::kB2BA:
      return kBoneCount * (kBoneCount - 1) / 2;
    case FeatureType::kB2PA:
      return kBonePlaneCount;
  }
  return 0;
}

void pose_features(const float* p, FeatureType type, float* out) {
  switch (type) {
    case FeatureType::kCoordinates:
      for (int k = 0; k < kPoseFloats; ++k) out[k] = static_cast<float>(p[k] / kCoordinateScale);
      return;
    case FeatureType::kJ2JD:
      for (int i = 0; i < kJointCount; ++i) {
        for (int j = i + 1; j < kJointCount; ++j) {
          *out++ = static_cast<float>(norm(sub(joint(p, i), joint(p, j))) / kDistanceScale);
        }
      }
      return;
    case FeatureType::kB2BA:
      for (int i = 1; i < kJointCount; ++i) {
        for (int j = i + 1; j < kJointCount; ++j) {
          const Vec a = bone(p, i);
          const Vec b = bone(p, j);
          const double c = dot(a, b) / (norm(a) * norm(b));
          *out++ = static_cast<float>(std::acos(std::clamp(c, -1.0, 1.0)) / kPi);
        }
      }
      return;
    case FeatureType::kB2PA:
      for (const BonePlane& bp : kBonePlanes) {
        const Vec u = sub(joint(p, bp.plane.b), joint(p, bp.plane.a));
        const Vec v = sub(joint(p, bp.plane.c), joint(p, bp.plane.a));
        const Vec d = bone(p, bp.bone);
        // Not normalizing by |u x v| lets the feature fade to 0 as a straightening limb's plane
        // degenerates, instead of jumping with a noisy normal.
        const double s = dot(cross(u, v), d) / (norm(u) * norm(v) * norm(d));
        *out++ = static_cast<float>(std::asin(std::clamp(s, -1.0, 1.0)) / (kPi / 2));
      }
      return;
  }
}

std::vector<float> features_of(const std::vector<const float*>& poses, FeatureType type) {
  const auto dim = static_cast<std::size_t>(feature_dimension(type));
  std::vector<float> out(poses.size() * dim);
  for (std::size_t i = 0; i < poses.size(); ++i) pose_features(poses[i], type, &out[i * dim]);
  return out;
}

}  // namespace posetree
