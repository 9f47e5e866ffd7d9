// One frame of the 16 joints to a normalized pose: standard bone lengths, root at the origin,
// hip line along +x. Shared by the importer and the daemon's raw windows, so it needs no reader.
#pragma once

#include <cstddef>
#include <vector>

#include "posetree/core/skeleton16.h"

namespace posetree {

// Positions of the 16 joints over frames (frames x 16 x 3, doubles), at a frame rate.
struct JointTrack {
  double fps = 0;
  std::vector<double> xyz;
  std::size_t frame_count() const { return xyz.size() / kPoseFloats; }
};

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
