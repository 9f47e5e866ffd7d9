// Splitting (Zhuang et al. 1998): sequential threshold clustering, the second baseline.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

struct SplittingResult {
  std::vector<std::int64_t> labels;  // per frame, the frame that opened its cluster
  std::int64_t k = 0;
  double threshold = 0;  // metres of the largest joint distance (-pose_similarity)
};

// In frame order, each pose joins the cluster whose representative (its first pose) is nearest,
// if within `threshold`, else opens a new cluster.
SplittingResult split_by_threshold(const float* poses, std::int64_t n, double threshold,
                                   int threads = 2);

// The threshold found by bisection whose cluster count is nearest to k (the smaller threshold
// on ties). Errors: k outside [1, n].
Result<SplittingResult> split_to_k(const float* poses, std::int64_t n, std::int64_t k,
                                   int threads = 2);

}  // namespace posetree
