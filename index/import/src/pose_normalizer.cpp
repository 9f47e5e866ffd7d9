#include "posetree/import/pose_normalizer.h"

#include <cmath>

#include "posetree/core/text_input.h"

namespace posetree {

Result<UpAxis> parse_up_axis(std::string_view text) {
  static constexpr std::pair<std::string_view, UpAxis> kNames[] = {
      {"x", UpAxis::kPosX}, {"+x", UpAxis::kPosX}, {"-x", UpAxis::kNegX},
      {"y", UpAxis::kPosY}, {"+y", UpAxis::kPosY}, {"-y", UpAxis::kNegY},
      {"z", UpAxis::kPosZ}, {"+z", UpAxis::kPosZ}, {"-z", UpAxis::kNegZ}};
  for (const auto& [name, axis] : kNames) {
    if (iequals(text, name)) return axis;
  }
  return Error{"--up: '" + std::string(text) + "' is not one of x, y, z, -x, -y, -z"};
}

std::string_view up_axis_name(UpAxis axis) {
  static constexpr std::string_view kNames[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  return kNames[static_cast<int>(axis)];
}

UpAxis detect_up_axis(const RawClip& clip, const JointMap& map) {
  Eigen::Vector3d v = clip.rest[map.index[kHead]] -
                      0.5 * (clip.rest[map.index[kLAnkle]] + clip.rest[map.index[kRAnkle]]);
  if (v.norm() < 1e-9 && clip.frame_count() > 0) {
    v = clip.position(0, map.index[kHead]) -
        0.5 * (clip.position(0, map.index[kLAnkle]) + clip.position(0, map.index[kRAnkle]));
  }
  int axis = 0;
  v.cwiseAbs().maxCoeff(&axis);
  return static_cast<UpAxis>(2 * axis + (v[axis] < 0 ? 1 : 0));
}

Eigen::Matrix3d rotation_to_y_up(UpAxis axis) {
  Eigen::Matrix3d r;
  switch (axis) {
    case UpAxis::kPosX:
      r << 0, -1, 0, 1, 0, 0, 0, 0, 1;
      break;
    case UpAxis::kNegX:
      r << 0, 1, 0, -1, 0, 0, 0, 0, 1;
      break;
    case UpAxis::kPosY:
      r.setIdentity();
      break;
    case UpAxis::kNegY:
      r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      break;
    case UpAxis::kPosZ:
      r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
      break;
    case UpAxis::kNegZ:
      r << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      break;
  }
  return r;
}

JointTrack extract_joints(const RawClip& clip, const JointMap& map, const Eigen::Matrix3d& up,
                          std::size_t first_frame) {
  JointTrack track;
  track.fps = clip.fps;
  const std::size_t frames = clip.frame_count();
  if (first_frame >= frames) return track;
  track.xyz.resize((frames - first_frame) * kPoseFloats);
  double* out = track.xyz.data();
  for (std::size_t f = first_frame; f < frames; ++f) {
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3d p = up * clip.position(f, map.index[j]);
      *out++ = p.x();
      *out++ = p.y();
      *out++ = p.z();
    }
  }
  return track;
}

Status check_rest_bones(const RawClip& clip, const JointMap& map) {
  double size = 0;
  for (int j = 1; j < kJointCount; ++j) {
    size = std::max(size, (clip.rest[map.index[j]] - clip.rest[map.index[kRoot]]).norm());
  }
  for (int j = 1; j < kJointCount; ++j) {
    const int p = kJointParent[j];
    const double len = (clip.rest[map.index[j]] - clip.rest[map.index[p]]).norm();
    if (!(len > 1e-6 * size)) {
      return Error{clip.source + ": bone " + std::string(kJointNames[p]) + "-" +
                   std::string(kJointNames[j]) + " has zero length in the source skeleton ('" +
                   clip.joint_names[map.index[p]] + "' and '" + clip.joint_names[map.index[j]] +
                   "' coincide at rest; joint map: " + map.origin + ")"};
    }
  }
  return Ok{};
}

}  // namespace posetree
