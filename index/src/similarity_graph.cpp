#include "posetree/similarity_graph.h"

#include <algorithm>
#include <utility>

#include "parallel_blocks.h"
#include "posetree/pose_similarity.h"
#include "posetree/skeleton16.h"

namespace posetree {
namespace {

// Histogram over [-kRange, 0] m; normalized poses are far closer than 8 m, and outliers are
// clamped into the end bins, which only matters if the median itself lay beyond 8 m.
constexpr double kRange = 8.0;
constexpr std::int64_t kBins = std::int64_t{1} << 22;

std::int64_t bin_of(float s) {
  const double x = (static_cast<double>(s) + kRange) / kRange * static_cast<double>(kBins);
  return std::clamp<std::int64_t>(static_cast<std::int64_t>(x), 0, kBins - 1);
}

// Calls fn(i, j, s) for every pair i < j, rows split over threads; fn gets the thread's block.
template <class Fn>
void for_pairs(const float* poses, std::int64_t n, int threads, Fn&& fn) {
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      for (std::int64_t j = i + 1; j < n; ++j) {
        fn(begin, pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats));
      }
    }
  });
}

}  // namespace

SimilarityGraph knn_similarity_graph(const float* poses, std::int64_t n, int k, int threads) {
  const std::int64_t kk = std::min<std::int64_t>(k, std::max<std::int64_t>(n - 1, 0));
  std::vector<std::int64_t> nearest(static_cast<std::size_t>(n * kk));
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<std::pair<float, std::int64_t>> row;
    for (std::int64_t i = begin; i < end; ++i) {
      row.clear();
      for (std::int64_t j = 0; j < n; ++j) {
        if (j != i)
          row.emplace_back(-pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats), j);
      }
      std::partial_sort(row.begin(), row.begin() + kk, row.end());
      for (std::int64_t q = 0; q < kk; ++q) nearest[i * kk + q] = row[q].second;
    }
  });
  // Union of both directions, so that the graph is symmetric.
  std::vector<std::vector<std::int64_t>> adjacency(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t q = 0; q < kk; ++q) {
      adjacency[i].push_back(nearest[i * kk + q]);
      adjacency[nearest[i * kk + q]].push_back(i);
    }
  }
  SimilarityGraph g;
  g.n = n;
  g.row_begin.push_back(0);
  for (std::int64_t i = 0; i < n; ++i) {
    std::vector<std::int64_t>& adj = adjacency[i];
    std::sort(adj.begin(), adj.end());
    adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
    for (std::int64_t j : adj) {
      g.column.push_back(j);
      g.similarity.push_back(pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats));
    }
    g.row_begin.push_back(static_cast<std::int64_t>(g.column.size()));
    std::vector<std::int64_t>().swap(adj);
  }
  return g;
}

double exact_median_similarity(const float* poses, std::int64_t n, int threads) {
  if (n < 2) return 0;
  const std::int64_t blocks = std::max<std::int64_t>(1, std::min<std::int64_t>(threads, n));
  std::vector<std::vector<std::int64_t>> counts(static_cast<std::size_t>(n));
  // One histogram per thread block (keyed by the block's first row), merged after.
  std::vector<std::int64_t> keys;
  const std::int64_t step = (n + blocks - 1) / blocks;
  for (std::int64_t b = 0; b < n; b += step) {
    keys.push_back(b);
    counts[b].assign(kBins, 0);
  }
  for_pairs(poses, n, threads, [&](std::int64_t block, float s) { ++counts[block][bin_of(s)]; });
  std::vector<std::int64_t> total(kBins, 0);
  for (std::int64_t key : keys) {
    for (std::int64_t b = 0; b < kBins; ++b) total[b] += counts[key][b];
    std::vector<std::int64_t>().swap(counts[key]);
  }
  const std::int64_t m = n * (n - 1) / 2;
  const std::int64_t lo_rank = (m - 1) / 2, hi_rank = m / 2;  // 0-based middle ranks
  std::int64_t lo_bin = -1, hi_bin = -1, below_lo = 0, seen = 0;
  for (std::int64_t b = 0; b < kBins && hi_bin < 0; ++b) {
    if (lo_bin < 0 && seen + total[b] > lo_rank) {
      lo_bin = b;
      below_lo = seen;
    }
    if (seen + total[b] > hi_rank) hi_bin = b;
    seen += total[b];
  }
  std::vector<std::vector<float>> found(keys.size());
  for_pairs(poses, n, threads, [&](std::int64_t block, float s) {
    const std::int64_t b = bin_of(s);
    if (b >= lo_bin && b <= hi_bin) found[block / step].push_back(s);
  });
  std::vector<float> values;
  for (const std::vector<float>& f : found) values.insert(values.end(), f.begin(), f.end());
  std::sort(values.begin(), values.end());
  const double lo = values[lo_rank - below_lo];
  const double hi = values[hi_rank - below_lo];
  return (lo + hi) / 2;
}

}  // namespace posetree
