// Resampling of joint tracks to a target frame rate by linear interpolation of positions.
#pragma once

#include "posetree/core/frame_normalizer.h"

namespace posetree {

// Frames at t = k / target_fps for every t within the source's duration. Interpolated bones are
// slightly short; normalize_frame restores the standard lengths afterwards.
JointTrack resample(const JointTrack& source, double target_fps);

// How many frames resample() makes of `frames` at `source_fps` (known before any work).
std::size_t resampled_frame_count(std::size_t frames, double source_fps, double target_fps);

}  // namespace posetree
