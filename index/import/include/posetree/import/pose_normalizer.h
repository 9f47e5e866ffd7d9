// From a source clip to the 16 joints, Y up: up-axis detection, joint extraction, rest-bone checks
// (the per-frame normalization itself is posetree/core/frame_normalizer.h).
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "posetree/core/frame_normalizer.h"
#include "posetree/core/result.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

enum class UpAxis { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };

// "y", "+y", "-z", ... (case-insensitive).
Result<UpAxis> parse_up_axis(std::string_view text);
std::string_view up_axis_name(UpAxis axis);

// The source's up axis: the dominant axis from the ankles' midpoint to the head at rest.
UpAxis detect_up_axis(const RawClip& clip, const JointMap& map);

// The proper rotation that takes `axis` to +Y.
Eigen::Matrix3d rotation_to_y_up(UpAxis axis);

// The mapped joints of every frame from `first_frame` on, rotated so that Y is up.
JointTrack extract_joints(const RawClip& clip, const JointMap& map, const Eigen::Matrix3d& up,
                          std::size_t first_frame);

// Errors when a bone of the 16-joint model has no length in the source's rest pose.
Status check_rest_bones(const RawClip& clip, const JointMap& map);

}  // namespace posetree
