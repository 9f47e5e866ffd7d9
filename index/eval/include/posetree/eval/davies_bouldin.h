// The Davies-Bouldin index of a clustering, the seed's measure of the abstraction (lower: better).
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// As scikit-learn's davies_bouldin_score: centroids are member means, s_i the mean Euclidean
// distance of cluster i's members to its centroid, DB = mean over i of max over j != i of
// (s_i + s_j) / |c_i - c_j|. Labels are any integers; at least two clusters are required.
Result<double> davies_bouldin(const float* points, std::int64_t n, int d,
                              const std::vector<std::int64_t>& labels);

}  // namespace posetree
