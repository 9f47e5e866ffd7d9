// KMeans (k-means++ seeding, Lloyd iterations): the abstraction stage's baseline at a given k.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

struct KMeansResult {
  std::vector<std::int64_t> labels;  // cluster index per point, 0..k-1
  std::vector<float> centers;        // k x d
  int iterations = 0;
  bool converged = false;  // labels stopped changing before max_iter
  double inertia = 0;      // sum of squared distances to the assigned centre
};

// Clusters n points of d floats into k clusters; the same seed gives the same result for any
// thread count. Errors: k outside [1, n], d < 1, max_iter < 1, non-finite values.
Result<KMeansResult> kmeans(const float* points, std::int64_t n, int d, std::int64_t k,
                            std::uint64_t seed, int max_iter = 300, int threads = 2);

}  // namespace posetree
