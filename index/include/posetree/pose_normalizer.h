// Turns the 16 mapped source joints into normalized poses: Y up, standard bone lengths, facing +z.
#pragma once

#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "posetree/joint_map.h"
#include "posetree/raw_clip.h"
#include "posetree/result.h"
#include "posetree/skeleton16.h"

namespace posetree {

enum class UpAxis { kPosX, kNegX, kPosY, kNegY, kPosZ, kNegZ };

// "y", "+y", "-z", ... (case-insensitive).
Result<UpAxis> parse_up_axis(std::string_view text);
std::string_view up_axis_name(UpAxis axis);

// The source's up axis: the dominant axis from the ankles' midpoint to the head at rest.
UpAxis detect_up_axis(const RawClip& clip, const JointMap& map);

// The proper rotation that takes `axis` to +Y.
Eigen::Matrix3d rotation_to_y_up(UpAxis axis);

// Positions of the 16 joints over frames (frames x 16 x 3, doubles), at a frame rate.
struct JointTrack {
  double fps = 0;
  std::vector<double> xyz;
  std::size_t frame_count() const { return xyz.size() / kPoseFloats; }
};

// The mapped joints of every frame from `first_frame` on, rotated so that Y is up.
JointTrack extract_joints(const RawClip& clip, const JointMap& map, const Eigen::Matrix3d& up,
                          std::size_t first_frame);

// Errors when a bone of the 16-joint model has no length in the source's rest pose.
Status check_rest_bones(const RawClip& clip, const JointMap& map);

// Keeps the last usable facing for frames whose hip and shoulder lines are both vertical.
struct FacingState {
  double cos = 1;
  double sin = 0;
};

// One frame: standard bone lengths along the source bones' directions (`fallback` gives the
// direction of a bone whose source length is zero), root at the origin, hip line along +x.
void normalize_frame(const double* joints48, const double* fallback48, FacingState& facing,
                     float* out48);

}  // namespace posetree
