#include "posetree/core/resampler.h"

#include <cmath>

namespace posetree {

std::size_t resampled_frame_count(std::size_t frames, double source_fps, double target_fps) {
  if (frames == 0 || source_fps == target_fps) return frames;
  const double ratio = source_fps / target_fps;  // source frames per target frame
  // Frames whose time falls within the source; the epsilon keeps 120 -> 30 exact at the end.
  return static_cast<std::size_t>(std::floor((frames - 1) / ratio + 1e-9)) + 1;
}

JointTrack resample(const JointTrack& source, double target_fps) {
  const std::size_t n = source.frame_count();
  if (n == 0 || source.fps == target_fps) {
    JointTrack same = source;
    same.fps = target_fps;
    return same;
  }
  const double ratio = source.fps / target_fps;  // source frames per target frame
  const std::size_t count = resampled_frame_count(n, source.fps, target_fps);
  JointTrack out;
  out.fps = target_fps;
  out.xyz.resize(count * kPoseFloats);
  for (std::size_t k = 0; k < count; ++k) {
    double u = k * ratio;
    const double nearest = std::round(u);
    if (std::abs(u - nearest) < 1e-9) u = nearest;
    const auto i = std::min(static_cast<std::size_t>(u), n - 1);
    const std::size_t i1 = std::min(i + 1, n - 1);
    const double a = u - static_cast<double>(i);
    const double* p0 = &source.xyz[i * kPoseFloats];
    const double* p1 = &source.xyz[i1 * kPoseFloats];
    double* q = &out.xyz[k * kPoseFloats];
    for (int c = 0; c < kPoseFloats; ++c) q[c] = p0[c] + a * (p1[c] - p0[c]);
  }
  return out;
}

}  // namespace posetree
