// Dynamic time warping of pose windows: the exact baseline the codes' Euclidean distance (ELS) is
// measured against (seed section 4.3).
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/result.h"

namespace posetree::encoder {

// A window of `frames` poses, `dim` floats each, row-major (not owned).
struct PoseWindow {
  const float* poses = nullptr;
  int frames = 0;
};

// Exact multivariate DTW: the least sum over a warping path of per-frame Euclidean distances.
// band < 0: unconstrained; band >= 0: Sakoe-Chiba band, |i - j| <= band for equal lengths, and
// about the scaled diagonal in frames of the longer window otherwise (symmetric in a and b).
// Returns +infinity when the band admits no path.
double dtw_distance(const PoseWindow& a, const PoseWindow& b, int dim, int band = -1);

// The symmetric matrix (n x n, row-major) of DTW distances between all windows, rows split
// over `threads`.
Result<std::vector<double>> dtw_distance_matrix(const std::vector<PoseWindow>& windows, int dim,
                                                int band = -1, int threads = 2);

}  // namespace posetree::encoder
