#include "sparse_ap_labels.h"

#include <limits>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/pose_vp_tree.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"

namespace posetree {
namespace {

// The index into `ex` of the exemplar most similar to pose i (first on ties).
std::size_t nearest(const float* poses, std::int64_t i, const std::vector<std::int64_t>& ex,
                    double preference) {
  std::size_t best = 0;
  double best_s = -std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < ex.size(); ++q) {
    const double s = ex[q] == i
                         ? preference
                         : pose_similarity(poses + i * kPoseFloats, poses + ex[q] * kPoseFloats);
    if (s > best_s) {
      best_s = s;
      best = q;
    }
  }
  return best;
}

// Per point of [lo, hi), the index into `ex` of its most similar exemplar (first on ties);
// exemplars map to themselves. Beyond 64 exemplars through a vantage-point tree over them, which
// finds the same one: it orders by (distance, position in ex). Gathered from every rank.
std::vector<std::int64_t> assign(const float* poses, const std::vector<std::int64_t>& ex,
                                 double preference, int threads, const RowShards& shards,
                                 RankExchange& exchange) {
  const std::int64_t lo = shards.begin(exchange.rank()), hi = shards.end(exchange.rank());
  std::vector<std::int64_t> c(static_cast<std::size_t>(hi - lo));
  if (ex.size() > 64) {
    std::vector<float> ex_poses;
    ex_poses.reserve(ex.size() * kPoseFloats);
    for (std::int64_t e : ex) {
      ex_poses.insert(ex_poses.end(), poses + e * kPoseFloats, poses + (e + 1) * kPoseFloats);
    }
    const PoseVpTree tree(ex_poses.data(), static_cast<std::int64_t>(ex.size()));
    parallel_blocks(hi - lo, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        c[r] = tree.nearest(poses + (lo + r) * kPoseFloats, 1).front().second;
      }
    });
  } else {
    parallel_blocks(hi - lo, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        c[r] = static_cast<std::int64_t>(nearest(poses, lo + r, ex, preference));
      }
    });
  }
  std::vector<std::int64_t> all = gather_all(exchange, c);
  for (std::size_t q = 0; q < ex.size(); ++q) all[ex[q]] = static_cast<std::int64_t>(q);
  return all;
}

}  // namespace

std::vector<std::int64_t> sparse_ap_labels(const float* poses, std::int64_t n,
                                           std::vector<std::int64_t> ex, double preference,
                                           int threads, const RowShards& shards,
                                           RankExchange& exchange) {
  const std::vector<std::int64_t> first = assign(poses, ex, preference, threads, shards, exchange);
  std::vector<std::vector<std::int64_t>> members(ex.size());
  for (std::int64_t i = 0; i < n; ++i) members[first[i]].push_back(i);
  // scikit-learn's refinement with exact similarities: each cluster's exemplar becomes the
  // member with the largest summed similarity to the cluster (self counts as the preference).
  // Clusters in contiguous blocks over ranks; each sum runs in member order on one thread.
  const RowShards clusters = row_shards(static_cast<std::int64_t>(ex.size()), exchange.ranks());
  const std::int64_t c0 = clusters.begin(exchange.rank()), c1 = clusters.end(exchange.rank());
  std::vector<std::int64_t> mine(ex.begin() + c0, ex.begin() + c1);
  parallel_blocks(c1 - c0, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t q = b; q < e; ++q) {
      const std::vector<std::int64_t>& ii = members[c0 + q];
      double best_sum = -std::numeric_limits<double>::infinity();
      for (std::int64_t j : ii) {
        double sum = 0;
        for (std::int64_t row : ii) {
          sum += row == j ? preference
                          : pose_similarity(poses + row * kPoseFloats, poses + j * kPoseFloats);
        }
        if (sum > best_sum) {
          best_sum = sum;
          mine[q] = j;
        }
      }
    }
  });
  ex = gather_all(exchange, mine);
  const std::vector<std::int64_t> second = assign(poses, ex, preference, threads, shards, exchange);
  std::vector<std::int64_t> labels(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) labels[i] = ex[second[i]];
  return labels;
}

}  // namespace posetree
