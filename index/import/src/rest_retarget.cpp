#include "posetree/import/rest_retarget.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "posetree/core/posed_skeleton.h"
#include "posetree/core/text_input.h"

namespace posetree {
namespace {

// The rotation about +Y that takes the T-pose's facing (hip line along +x) to the rest pose's.
Eigen::Matrix3d rest_facing(const std::array<Eigen::Vector3d, kJointCount>& rest) {
  Eigen::Vector3d line = rest[kLHip] - rest[kRHip];
  if (std::hypot(line.x(), line.z()) < 1e-9 * (1 + line.norm())) {
    line = rest[kLShoulder] - rest[kRShoulder];
  }
  const double angle = std::atan2(-line.z(), line.x());
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

// Bones whose direction is where a rig places a joint rather than where a limb points: the hip
// and shoulder joints off the trunk, the head joint atop the neck, the hand joint beyond the
// forearm. They take their carrier's rotation from the rest pose onto the T-pose.
constexpr std::array<bool, kJointCount> kPlacedBone = {
    false,                 // root
    false, false, true,    // root-spine, spine-neck, neck-head
    true,  false, true,    // neck-l_shoulder, l_shoulder-l_elbow, l_elbow-l_wrist
    true,  false, true,    // neck-r_shoulder, r_shoulder-r_elbow, r_elbow-r_wrist
    true,  false, false,   // root-l_hip, l_hip-l_knee, l_knee-l_ankle
    true,  false, false};  // root-r_hip, r_hip-r_knee, r_knee-r_ankle

// The shortest rotation from bone j's T-pose direction to `d`.
Eigen::Matrix3d swing_from_tpose(int j, const Eigen::Vector3d& d) {
  const Eigen::Vector3d t(kTPoseDirection[j][0], kTPoseDirection[j][1], kTPoseDirection[j][2]);
  return Eigen::Quaterniond::FromTwoVectors(t, d).toRotationMatrix();
}

// The two-bone chains posed by their reach (their middle and end joints; the start is the
// middle's parent): legs, arms and the trunk (root, chest, neck).
constexpr std::array<std::array<int, 2>, 5> kReachChains = {{{kLKnee, kLAnkle},
                                                             {kRKnee, kRAnkle},
                                                             {kLElbow, kLWrist},
                                                             {kRElbow, kRWrist},
                                                             {kSpine, kNeck}}};

// A two-bone chain of the standard skeleton posed so that its reach (start to end) keeps the
// source's direction and extension (reach over the sum of its two bones), bent in the source's
// plane: rigs that divide a chain otherwise (the Daz thigh is 14% shorter than the ASF femur and
// its shin 9% longer; its chest sits lower on the spine) reach the same foot, hand and neck with
// other bone angles. Writes the two bones' directions; false where the source chain is degenerate
// (no reach, or bent with no plane to bend in), which keeps the bones' own directions.
bool reach_directions(const Eigen::Vector3d& start, const Eigen::Vector3d& middle,
                      const Eigen::Vector3d& end, int mid_joint, int end_joint,
                      Eigen::Vector3d* upper, Eigen::Vector3d* lower) {
  const Eigen::Vector3d reach = end - start;
  const double source_sum = (middle - start).norm() + (end - middle).norm();
  if (source_sum < 1e-12 || reach.norm() < 1e-9 * source_sum) return false;
  const double a = kStandardBoneLength[mid_joint], b = kStandardBoneLength[end_joint];
  const double c = std::clamp(reach.norm() / source_sum * (a + b), std::abs(a - b) + 1e-9, a + b);
  const Eigen::Vector3d u = reach.normalized();
  Eigen::Vector3d w = (middle - start) - (middle - start).dot(u) * u;  // the bend, across u
  const double cos_upper = std::clamp((a * a + c * c - b * b) / (2 * a * c), -1.0, 1.0);
  const double sin_upper = std::sqrt(1 - cos_upper * cos_upper);
  if (w.norm() < 1e-9 * source_sum) {
    if (sin_upper > 1e-6) return false;  // bent with no plane to bend in
    w = Eigen::Vector3d::Zero();
  } else {
    w.normalize();
  }
  const Eigen::Vector3d knee = a * (cos_upper * u + sin_upper * w);
  *upper = knee / a;
  *lower = (c * u - knee) / b;
  return true;
}

}  // namespace

bool is_placed_bone(int j) {
  return j > 0 && j < kJointCount && kPlacedBone[j];
}

Result<Normalization> parse_normalization(std::string_view text) {
  if (iequals(text, "retarget")) return Normalization::kRetarget;
  if (iequals(text, "rest")) return Normalization::kRest;
  if (iequals(text, "directions")) return Normalization::kDirections;
  return Error{"--normalize: '" + std::string(text) + "' is not one of retarget, rest, directions"};
}

std::string_view normalization_name(Normalization n) {
  static constexpr std::string_view kNames[] = {"retarget", "rest", "directions"};
  return kNames[static_cast<int>(n)];
}

Result<RestPose> parse_rest_pose(std::string_view text) {
  if (iequals(text, "bind")) return RestPose::kBind;
  if (iequals(text, "first-frame")) return RestPose::kFirstFrame;
  return Error{"--rest: '" + std::string(text) + "' is not one of bind, first-frame"};
}

std::string_view rest_pose_name(RestPose r) {
  return r == RestPose::kBind ? "bind" : "first-frame";
}

std::array<int, kJointCount> bone_carriers(const RawClip& clip, const JointMap& map) {
  double size = 0;
  for (const Eigen::Vector3d& p : clip.rest) size = std::max(size, (p - clip.rest[0]).norm());
  std::array<int, kJointCount> carriers{};
  carriers[kRoot] = map.index[kRoot];
  for (int j = 1; j < kJointCount; ++j) {
    const int end = map.index[j];
    const int start = map.index[kJointParent[j]];
    int carrier = clip.parents[end] < 0 ? end : clip.parents[end];
    // A joint at its parent's place (an offset of zero, to float precision: FBX and glTF store
    // floats) is moved by the grandparent's rotation.
    while (carrier != start && clip.parents[carrier] >= 0 &&
           (clip.rest[carrier] - clip.rest[end]).norm() <= 1e-5 * size) {
      carrier = clip.parents[carrier];
    }
    carriers[j] = carrier;
  }
  return carriers;
}

JointTrack retarget_joints(const RawClip& clip, const JointMap& map, const Eigen::Matrix3d& up,
                           std::size_t first_frame, RestPose rest, bool all) {
  JointTrack track;
  track.fps = clip.fps;
  const std::size_t frames = clip.frame_count();
  if (first_frame >= frames) return track;
  const std::array<int, kJointCount> carriers = bone_carriers(clip, map);
  const bool bind = rest == RestPose::kBind;
  std::array<Eigen::Vector3d, kJointCount> rest_joints;
  for (int j = 0; j < kJointCount; ++j) {
    const int s = map.index[j];
    rest_joints[j] = up * (bind ? clip.rest[s] : clip.position(0, s));
  }
  const Eigen::Matrix3d facing = rest_facing(rest_joints);
  // Per bone: the up axis, the carrier's rest rotation undone and the T-pose turned to the rest's
  // facing, so that frame f's bone rotation is up * R_f * (this).
  std::array<Eigen::Matrix3d, kJointCount> from_tpose;
  for (int j = 1; j < kJointCount; ++j) {
    const int c = carriers[j];
    const Eigen::Quaterniond r = bind ? clip.rest_rotations[c] : clip.rotation(0, c);
    from_tpose[j] = r.toRotationMatrix().transpose() * up.transpose() * facing;
  }
  // The hands: the forearm's axis at rest is taken to be the upper arm's (a rest pose's arm is
  // straight), not the hand joint's direction, which rigs put off the axis (Daz: 17 degrees);
  // held in the forearm carrier's frame, so its twist does not swing the hand.
  std::array<Eigen::Vector3d, kJointCount> carried_axis;
  for (int j : {kLWrist, kRWrist}) {
    const int c = carriers[j];
    const Eigen::Quaterniond r = bind ? clip.rest_rotations[c] : clip.rotation(0, c);
    const int elbow = kJointParent[j];
    carried_axis[j] =
        r.inverse() * (up.transpose() * (rest_joints[elbow] - rest_joints[kJointParent[elbow]]));
  }
  track.xyz.resize((frames - first_frame) * kPoseFloats);
  std::array<Eigen::Matrix3d, kJointCount> rotations;
  rotations[0].setIdentity();
  for (std::size_t f = first_frame; f < frames; ++f) {
    for (int j = 1; j < kJointCount; ++j) {
      rotations[j] = up * clip.rotation(f, carriers[j]).toRotationMatrix() * from_tpose[j];
    }
    const Eigen::Vector3d root = up * clip.position(f, map.index[kRoot]);
    if (!all) {  // with `all`, every bone onto the T-pose: the hands and chains too
      for (int j : {kLWrist, kRWrist}) {
        const Eigen::Vector3d d = up * (clip.rotation(f, carriers[j]) * carried_axis[j]);
        if (d.norm() > 1e-12) rotations[j] = swing_from_tpose(j, d);
      }
      for (int j = 1; j < kJointCount; ++j) {
        if (kPlacedBone[j]) continue;
        // A limb or trunk segment points where the source's does (a zero one keeps its
        // rotation): what a chain keeps where its reach is degenerate.
        const Eigen::Vector3d d =
            up * (clip.position(f, map.index[j]) - clip.position(f, map.index[kJointParent[j]]));
        if (d.norm() > 1e-12) rotations[j] = swing_from_tpose(j, d);
      }
      for (const std::array<int, 2>& chain : kReachChains) {
        const int mid = chain[0], end = chain[1];
        const Eigen::Vector3d start = up * clip.position(f, map.index[kJointParent[mid]]);
        const Eigen::Vector3d middle = up * clip.position(f, map.index[mid]);
        Eigen::Vector3d tip = up * clip.position(f, map.index[end]);
        if (kPlacedBone[end]) {  // a placed end (the hand) is reached where its bone points
          const Eigen::Vector3d t(kTPoseDirection[end][0], kTPoseDirection[end][1],
                                  kTPoseDirection[end][2]);
          tip = middle + (tip - middle).norm() * (rotations[end] * t);
        }
        Eigen::Vector3d upper, lower;
        if (reach_directions(start, middle, tip, mid, end, &upper, &lower)) {
          rotations[mid] = swing_from_tpose(mid, upper);
          rotations[end] = swing_from_tpose(end, lower);
        }
      }
    }
    pose_standard_skeleton(rotations, root, &track.xyz[(f - first_frame) * kPoseFloats]);
  }
  return track;
}

}  // namespace posetree
