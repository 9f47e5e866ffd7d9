#include "posetree/eval/kmeans.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "posetree/core/parallel_blocks.h"

namespace posetree {
namespace {

double squared(const float* a, const float* b, int d) {
  double sum = 0;
  for (int c = 0; c < d; ++c) {
    const double diff = static_cast<double>(a[c]) - static_cast<double>(b[c]);
    sum += diff * diff;
  }
  return sum;
}

// k-means++: the first centre uniformly, each next one with probability proportional to the
// squared distance to the nearest centre so far.
std::vector<float> seed_centers(const float* x, std::int64_t n, int d, std::int64_t k,
                                std::mt19937_64& rng, int threads) {
  std::vector<float> centers;
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::int64_t pick = std::uniform_int_distribution<std::int64_t>(0, n - 1)(rng);
  for (std::int64_t c = 0; c < k; ++c) {
    centers.insert(centers.end(), x + pick * d, x + (pick + 1) * d);
    const float* center = centers.data() + c * d;
    parallel_blocks(n, threads, [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t i = b; i < e; ++i)
        nearest[i] = std::min(nearest[i], squared(x + i * d, center, d));
    });
    double total = 0;
    for (double v : nearest) total += v;
    if (c + 1 == k) break;
    if (!(total > 0)) {  // every point sits on a centre: take the first points not yet chosen
      pick = (pick + 1) % n;
      continue;
    }
    double target = std::uniform_real_distribution<double>(0, total)(rng);
    pick = n - 1;
    for (std::int64_t i = 0; i < n; ++i) {
      target -= nearest[i];
      if (target < 0) {
        pick = i;
        break;
      }
    }
  }
  return centers;
}

}  // namespace

Result<KMeansResult> kmeans(const float* x, std::int64_t n, int d, std::int64_t k,
                            std::uint64_t seed, int max_iter, int threads) {
  if (d < 1) return Error{"kmeans: d must be at least 1"};
  if (k < 1 || k > n) {
    return Error{"kmeans: k must be in [1, n = " + std::to_string(n) + "], got " +
                 std::to_string(k)};
  }
  if (max_iter < 1) return Error{"kmeans: max_iter must be at least 1"};
  for (std::int64_t i = 0; i < n * d; ++i) {
    if (!std::isfinite(x[i]))
      return Error{"kmeans: point " + std::to_string(i / d) + " is not finite"};
  }
  std::mt19937_64 rng(seed);
  KMeansResult out;
  out.centers = seed_centers(x, n, d, k, rng, threads);
  out.labels.assign(static_cast<std::size_t>(n), -1);
  std::vector<double> best(static_cast<std::size_t>(n));
  for (int it = 0; it < max_iter; ++it) {
    std::atomic<std::int64_t> changed{0};
    parallel_blocks(n, threads, [&](std::int64_t b, std::int64_t e) {
      std::int64_t local = 0;
      for (std::int64_t i = b; i < e; ++i) {
        std::int64_t arg = 0;
        double low = std::numeric_limits<double>::infinity();
        for (std::int64_t c = 0; c < k; ++c) {
          const double v = squared(x + i * d, out.centers.data() + c * d, d);
          if (v < low) {
            low = v;
            arg = c;
          }
        }
        local += arg != out.labels[i];
        out.labels[i] = arg;
        best[i] = low;
      }
      changed += local;
    });
    out.iterations = it + 1;
    if (changed == 0) {
      out.converged = true;
      break;
    }
    // New centres: member means in double; an emptied cluster keeps its centre.
    std::vector<double> sum(static_cast<std::size_t>(k * d), 0.0);
    std::vector<std::int64_t> size(static_cast<std::size_t>(k), 0);
    for (std::int64_t i = 0; i < n; ++i) {
      ++size[out.labels[i]];
      for (int c = 0; c < d; ++c) sum[out.labels[i] * d + c] += x[i * d + c];
    }
    for (std::int64_t c = 0; c < k; ++c) {
      if (size[c] == 0) continue;
      for (int j = 0; j < d; ++j) {
        out.centers[c * d + j] = static_cast<float>(sum[c * d + j] / static_cast<double>(size[c]));
      }
    }
  }
  out.inertia = 0;
  for (double v : best) out.inertia += v;
  return out;
}

}  // namespace posetree
