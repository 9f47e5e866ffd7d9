#include "posetree/eval/davies_bouldin.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

namespace posetree {

Result<double> davies_bouldin(const float* x, std::int64_t n, int d,
                              const std::vector<std::int64_t>& labels) {
  if (static_cast<std::int64_t>(labels.size()) != n) {
    return Error{"davies_bouldin: " + std::to_string(labels.size()) + " labels for " +
                 std::to_string(n) + " points"};
  }
  std::map<std::int64_t, std::int64_t> index;  // label -> cluster 0..k-1, in label order
  for (std::int64_t l : labels) index.emplace(l, 0);
  std::int64_t k = 0;
  for (auto& [label, c] : index) c = k++;
  if (k < 2 || k >= n) {
    return Error{"davies_bouldin: needs 2 to n - 1 clusters, got " + std::to_string(k)};
  }
  std::vector<double> centroid(static_cast<std::size_t>(k * d), 0.0);
  std::vector<std::int64_t> size(static_cast<std::size_t>(k), 0);
  std::vector<std::int64_t> cluster(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    cluster[i] = index[labels[i]];
    ++size[cluster[i]];
    for (int j = 0; j < d; ++j) centroid[cluster[i] * d + j] += x[i * d + j];
  }
  for (std::int64_t c = 0; c < k; ++c) {
    for (int j = 0; j < d; ++j) centroid[c * d + j] /= static_cast<double>(size[c]);
  }
  std::vector<double> spread(static_cast<std::size_t>(k), 0.0);
  for (std::int64_t i = 0; i < n; ++i) {
    double sq = 0;
    for (int j = 0; j < d; ++j) {
      const double diff = x[i * d + j] - centroid[cluster[i] * d + j];
      sq += diff * diff;
    }
    spread[cluster[i]] += std::sqrt(sq);
  }
  for (std::int64_t c = 0; c < k; ++c) spread[c] /= static_cast<double>(size[c]);
  // scikit-learn returns 0 when every cluster is a point (np.allclose(intra_dists, 0)).
  if (*std::max_element(spread.begin(), spread.end()) <= 1e-8) return 0.0;
  double total = 0;
  for (std::int64_t a = 0; a < k; ++a) {
    double worst = 0;
    for (std::int64_t b = 0; b < k; ++b) {
      if (a == b) continue;
      double sq = 0;
      for (int j = 0; j < d; ++j) {
        const double diff = centroid[a * d + j] - centroid[b * d + j];
        sq += diff * diff;
      }
      // scikit-learn treats coinciding centroids as infinitely far apart.
      const double dist = sq > 0 ? std::sqrt(sq) : std::numeric_limits<double>::infinity();
      worst = std::max(worst, (spread[a] + spread[b]) / dist);
    }
    total += worst;
  }
  return total / static_cast<double>(k);
}

}  // namespace posetree
