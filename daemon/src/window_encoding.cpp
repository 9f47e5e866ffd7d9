#include <array>
#include <cmath>

#include "handlers.h"
#include "posetree/core/frame_normalizer.h"
#include "posetree/core/resampler.h"
#include "posetree/core/skeleton16.h"
#include "posetree/encoder/codes.h"

namespace posetree::daemon::detail {
namespace {

// A standard T-pose, Y up, facing +z: the direction of a bone the client sent with zero length.
std::array<double, kPoseFloats> standard_rest_pose() {
  static constexpr std::array<std::array<double, 3>, kJointCount> kDirection = {{
      {0, 0, 0},
      {0, 1, 0},
      {0, 1, 0},
      {0, 1, 0},
      {1, 0, 0},
      {1, 0, 0},
      {1, 0, 0},
      {-1, 0, 0},
      {-1, 0, 0},
      {-1, 0, 0},
      {1, 0, 0},
      {0, -1, 0},
      {0, -1, 0},
      {-1, 0, 0},
      {0, -1, 0},
      {0, -1, 0},
  }};
  std::array<double, kPoseFloats> pose{};
  for (int j = 1; j < kJointCount; ++j) {
    const int p = kJointParent[j];
    for (int k = 0; k < 3; ++k)
      pose[3 * j + k] = pose[3 * p + k] + kStandardBoneLength[j] * kDirection[j][k];
  }
  return pose;
}

// The window's 16-joint positions into ws.window_xyz and their frame count, or false naming the
// field at fault.
bool read_joint_window(const pr::WindowQuery& query, const Limits& limits, Workspace& ws,
                       std::uint32_t& frames, Outcome& failure) {
  const fb::Vector<float>* positions = query.positions();
  return window_frame_count(positions, kJointCount, limits, ws, frames, failure) &&
         read_finite_window(*positions, "positions", kJointCount, ws.window_xyz, ws, failure);
}

}  // namespace

bool window_frame_count(const fb::Vector<float>* positions, std::uint32_t joints,
                        const Limits& limits, Workspace& ws, std::uint32_t& frames,
                        Outcome& failure) {
  const std::uint32_t values = positions ? positions->size() : 0;
  if (values == 0 || values % (3 * joints) != 0) {
    failure = fail(ws, pr::StatusCode::InvalidArgument,
                   "knn: window.positions has %u floats, not a positive multiple of %u (%u joints "
                   "x 3)",
                   values, 3 * joints, joints);
    return false;
  }
  frames = values / (3 * joints);
  if (frames > limits.max_window_frames) {
    failure = fail(ws, pr::StatusCode::Oversized, "knn: a window of %u frames, more than %u",
                   frames, limits.max_window_frames);
    return false;
  }
  return true;
}

bool read_finite_window(const fb::Vector<float>& values, const char* field, std::uint32_t joints,
                        std::vector<double>& out, Workspace& ws, Outcome& failure) {
  out.resize(values.size());
  for (std::uint32_t i = 0; i < values.size(); ++i) {
    const float v = values.Get(i);
    if (!std::isfinite(v)) {
      failure = fail(ws, pr::StatusCode::InvalidArgument,
                     "knn: window.%s frame %u joint %u is not finite", field, i / (3 * joints),
                     (i / 3) % joints);
      return false;
    }
    out[i] = v;
  }
  return true;
}

bool encode_window(const ServedIndex& index, const pr::WindowQuery& query, const Limits& limits,
                   Workspace& ws, Outcome& failure) {
  const encoder::EncoderModel<float>* model = index.encoder();
  if (model == nullptr) {
    failure = fail(ws, pr::StatusCode::Unavailable, "knn: this index has no encoder for windows");
    return false;
  }
  const double fps = query.fps();
  if (!(fps >= 1 && fps <= 1000)) {
    failure =
        fail(ws, pr::StatusCode::InvalidArgument, "knn: window.fps = %g, not in 1..1000", fps);
    return false;
  }
  std::uint32_t frames = 0;
  const bool skeleton = query.joint_names() != nullptr && query.joint_names()->size() > 0;
  if (!(skeleton ? map_skeleton_window(query, limits, ws, frames, failure)
                 : read_joint_window(query, limits, ws, frames, failure)))
    return false;
  const double* xyz = ws.window_xyz.data();
  std::size_t count = frames;
  JointTrack resampled;
  if (std::abs(fps - index.fps()) > 1e-6 * index.fps()) {
    // The bound holds after resampling too: 900 frames at 1 fps would be 26,971 at 30 fps.
    const std::size_t at_index_rate = resampled_frame_count(frames, fps, index.fps());
    if (at_index_rate > limits.max_window_frames) {
      failure = fail(ws, pr::StatusCode::Oversized,
                     "knn: a window of %u frames at %g fps is %zu frames at %g fps, more than %u",
                     frames, fps, at_index_rate, index.fps(), limits.max_window_frames);
      return false;
    }
    // Another rate: resample as the importer does (this path allocates; same-rate windows do not).
    JointTrack source;
    source.fps = fps;
    source.xyz = ws.window_xyz;
    resampled = resample(source, index.fps());
    xyz = resampled.xyz.data();
    count = resampled.frame_count();
  }
  // Only the centre frame's segment reaches its code; frames after it are neither normalized
  // nor encoded (facing carries forward, so the frames before it are normalized in order).
  const int centre = static_cast<int>(count / 2);
  const Result<encoder::Segment> segment =
      encoder::stretch_segment(*model, static_cast<int>(count), centre);
  if (!segment) {
    failure = fail(ws, pr::StatusCode::Internal, "knn: %s", segment.error().message.c_str());
    return false;
  }
  static const std::array<double, kPoseFloats> rest = standard_rest_pose();
  const auto needed = static_cast<std::size_t>(segment.value().input_end);
  ws.window_poses.resize(needed * kPoseFloats);
  FacingState facing;
  for (std::size_t f = 0; f < needed; ++f)
    normalize_frame(xyz + f * kPoseFloats, rest.data(), facing, &ws.window_poses[f * kPoseFloats]);
  const Status encoded = encoder::encode_segment_frame(
      *model, ws.window_poses.data(), segment.value(), centre, ws.query_code.data(), ws.tape);
  if (!encoded) {
    failure = fail(ws, pr::StatusCode::Internal, "knn: %s", encoded.error().message.c_str());
    return false;
  }
  return true;
}

}  // namespace posetree::daemon::detail
