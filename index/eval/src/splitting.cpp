#include "posetree/eval/splitting.h"

#include <atomic>
#include <cstdlib>
#include <limits>
#include <string>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"

namespace posetree {
namespace {

// Bisection steps: 8 m / 2^40 is far below any pose difference that float32 can hold.
constexpr int kSteps = 40;
constexpr double kWidest = 8.0;

}  // namespace

SplittingResult split_by_threshold(const float* poses, std::int64_t n, double threshold,
                                   int threads) {
  SplittingResult out;
  out.threshold = threshold;
  std::vector<std::int64_t> reps;
  out.labels.resize(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    const float* p = poses + i * kPoseFloats;
    // The nearest representative; threads share the search once there are many.
    const int t = reps.size() > 4096 ? threads : 1;
    std::vector<std::pair<double, std::int64_t>> best(
        static_cast<std::size_t>(t), {std::numeric_limits<double>::infinity(), -1});
    std::atomic<int> slot{0};
    parallel_blocks(static_cast<std::int64_t>(reps.size()), t, [&](std::int64_t b, std::int64_t e) {
      std::pair<double, std::int64_t> local{std::numeric_limits<double>::infinity(), -1};
      for (std::int64_t r = b; r < e; ++r) {
        const double dist = -pose_similarity(p, poses + reps[r] * kPoseFloats);
        if (dist < local.first) local = {dist, r};
      }
      best[static_cast<std::size_t>(slot++)] = local;
    });
    std::pair<double, std::int64_t> nearest{std::numeric_limits<double>::infinity(), -1};
    for (const auto& b : best) {
      // Lowest distance, then lowest representative: the same answer whichever block finished
      // first.
      if (b.second >= 0 &&
          (b.first < nearest.first || (b.first == nearest.first && b.second < nearest.second))) {
        nearest = b;
      }
    }
    if (nearest.second >= 0 && nearest.first <= threshold) {
      out.labels[i] = reps[nearest.second];
    } else {
      reps.push_back(i);
      out.labels[i] = i;
    }
  }
  out.k = static_cast<std::int64_t>(reps.size());
  return out;
}

Result<SplittingResult> split_to_k(const float* poses, std::int64_t n, std::int64_t k,
                                   int threads) {
  if (k < 1 || k > n) {
    return Error{"splitting: k must be in [1, n = " + std::to_string(n) + "], got " +
                 std::to_string(k)};
  }
  double lo = 0, hi = kWidest;
  SplittingResult best = split_by_threshold(poses, n, lo, threads);
  for (int step = 0; step < kSteps && best.k != k; ++step) {
    const double mid = (lo + hi) / 2;
    SplittingResult trial = split_by_threshold(poses, n, mid, threads);
    const std::int64_t gap = std::llabs(trial.k - k), best_gap = std::llabs(best.k - k);
    if (gap < best_gap || (gap == best_gap && mid < best.threshold)) best = trial;
    if (trial.k > k) {
      lo = mid;  // too many clusters: a wider threshold
    } else {
      hi = mid;
    }
  }
  return best;
}

}  // namespace posetree
