// Retargeting through the rest pose: each bone of the 16-joint model takes its source joint's
// rotation relative to the rig's rest pose, applied to the standard T-pose (README, "Rest pose").
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

#include <Eigen/Core>

#include "posetree/core/frame_normalizer.h"
#include "posetree/core/result.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

// How frames become 16-joint poses. kRetarget: the bones that place joints (hips, shoulders,
// head, hands) through the rest pose, the two-bone chains (legs, arms, trunk) by their reach.
// kRest: every bone through the rest pose (rigs animated relative to their rest, e.g. an A-pose rig
// retargeted from a T-pose one). kDirections (the default, as the daemon normalizes raw windows):
// every source bone's direction (the method's original normalization).
enum class Normalization { kRetarget, kRest, kDirections };

// What a rig's rest pose is: its bind pose (BVH OFFSETs, the ASF's directions, FBX/glTF bind
// matrices), or its first frame (for files whose first frame is a T-pose and bind pose is not).
enum class RestPose { kBind, kFirstFrame };

// "retarget" | "rest" | "directions"; "bind" | "first-frame".
Result<Normalization> parse_normalization(std::string_view text);
std::string_view normalization_name(Normalization n);
Result<RestPose> parse_rest_pose(std::string_view text);
std::string_view rest_pose_name(RestPose r);

// Per bone of the 16-joint model (index: its end joint; 0 unused), the source joint whose rotation
// moves that end: the nearest ancestor of the end that does not coincide with it at rest.
std::array<int, kJointCount> bone_carriers(const RawClip& clip, const JointMap& map);

// True for the bones kRetarget takes through the rest pose (index: the bone's end joint).
bool is_placed_bone(int j);

// The mapped joints of every frame from `first_frame` on, retargeted onto the standard skeleton
// (Y up after `up`; standard bone lengths, the source root's position): the placed bones, or
// with `all` every bone, through the rest pose; the chains by the source's reach.
JointTrack retarget_joints(const RawClip& clip, const JointMap& map, const Eigen::Matrix3d& up,
                           std::size_t first_frame, RestPose rest, bool all);

}  // namespace posetree
