#include "posetree/abstraction/similarity_graph.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <utility>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/pose_vp_tree.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"
#include "similarity_rows.h"
#include "triangle_median.h"

namespace posetree {
namespace {

// Rows [lo, hi) of the union of both directions, so that the graph is symmetric: `nearest`
// holds rows lo..hi's kk nearest; each pair's reverse goes to its row's owner, then each row is
// sorted and made unique.
SimilarityGraph union_rows(const float* poses, std::int64_t n, std::int64_t kk,
                           const std::vector<std::int64_t>& nearest, const RowShards& shards,
                           RankExchange& exchange) {
  const std::int64_t lo = shards.begin(exchange.rank()), hi = shards.end(exchange.rank());
  std::vector<std::vector<std::int64_t>> reverse(static_cast<std::size_t>(exchange.ranks()));
  for (std::int64_t i = lo; i < hi; ++i) {
    for (std::int64_t q = 0; q < kk; ++q) {
      const std::int64_t j = nearest[(i - lo) * kk + q];
      std::vector<std::int64_t>& to = reverse[shards.owner(j)];
      to.push_back(j);
      to.push_back(i);
    }
  }
  std::int64_t sent = 0;
  for (int q = 0; q < exchange.ranks(); ++q)
    if (q != exchange.rank()) sent += static_cast<std::int64_t>(reverse[q].size() / 2);
  const std::vector<std::int64_t> got = exchange_lists(exchange, reverse);
  std::vector<std::int64_t> begin(static_cast<std::size_t>(hi - lo + 1), 0);
  for (std::int64_t i = lo; i < hi; ++i) begin[i - lo + 1] += kk;
  for (std::size_t p = 0; p < got.size(); p += 2) ++begin[got[p] - lo + 1];
  for (std::int64_t r = 0; r < hi - lo; ++r) begin[r + 1] += begin[r];
  std::vector<std::int64_t> fill(begin.begin(), begin.end() - 1);
  std::vector<std::int64_t> both(static_cast<std::size_t>(begin[hi - lo]));
  for (std::int64_t r = 0; r < hi - lo; ++r) {
    for (std::int64_t q = 0; q < kk; ++q) both[fill[r]++] = nearest[r * kk + q];
  }
  for (std::size_t p = 0; p < got.size(); p += 2) both[fill[got[p] - lo]++] = got[p + 1];
  SimilarityGraph g;
  g.n = n;
  g.first_row = lo;
  g.shards = shards;
  g.pairs_sent = sent;
  g.row_begin.reserve(static_cast<std::size_t>(hi - lo + 1));
  g.row_begin.push_back(0);
  for (std::int64_t i = lo; i < hi; ++i) {
    const auto b = both.begin() + begin[i - lo], e = both.begin() + begin[i - lo + 1];
    std::sort(b, e);
    const auto last = std::unique(b, e);
    for (auto it = b; it != last; ++it) {
      g.column.push_back(*it);
      g.similarity.push_back(pose_similarity(poses + i * kPoseFloats, poses + *it * kPoseFloats));
    }
    g.row_begin.push_back(static_cast<std::int64_t>(g.column.size()));
  }
  return g;
}

SimilarityGraph union_graph(const float* poses, std::int64_t n, std::int64_t kk,
                            const std::vector<std::int64_t>& nearest) {
  LocalExchange one;
  return union_rows(poses, n, kk, nearest, row_shards(n, 1), one);
}

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finalizer
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The median of values[0, m) as off_diagonal_median takes it (mean of the two middle ones).
double middle_of(std::vector<float>& values) {
  const std::size_t m = values.size();
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(values.begin(), mid, values.end());
  const double upper = static_cast<double>(*mid);
  if (m % 2 == 1) return upper;
  return (static_cast<double>(*std::max_element(values.begin(), mid)) + upper) / 2;
}

}  // namespace

SimilarityGraph knn_similarity_graph_brute_force(const float* poses, std::int64_t n, int k,
                                                 int threads) {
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
  return union_graph(poses, n, kk, nearest);
}

SimilarityGraph knn_similarity_graph(
    const float* poses, std::int64_t n, int k, int threads,
    const std::function<void(std::int64_t, std::int64_t)>& progress) {
  LocalExchange one;
  return knn_similarity_graph_shard(poses, n, k, threads, row_shards(n, 1), one, progress);
}

SimilarityGraph knn_similarity_graph_shard(
    const float* poses, std::int64_t n, int k, int threads, const RowShards& shards,
    RankExchange& exchange, const std::function<void(std::int64_t, std::int64_t)>& progress) {
  const std::int64_t kk = std::min<std::int64_t>(k, std::max<std::int64_t>(n - 1, 0));
  const std::int64_t lo = shards.begin(exchange.rank()), rows = shards.end(exchange.rank()) - lo;
  std::vector<std::int64_t> nearest(static_cast<std::size_t>(rows * kk));
  if (kk > 0 && rows > 0) {
    const PoseVpTree tree(poses, n);
    std::atomic<std::int64_t> done{0};
    parallel_blocks(rows, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t r = begin; r < end; ++r) {
        const std::int64_t i = lo + r;
        const std::vector<std::pair<float, std::int64_t>> row = tree.nearest(
            poses + i * kPoseFloats, static_cast<int>(kk), i, i - kk / 2 - 1, i + kk / 2 + 2);
        for (std::int64_t q = 0; q < kk; ++q) nearest[r * kk + q] = row[q].second;
        if ((r - begin) % 4096 == 4095) {
          const std::int64_t all = done.fetch_add(4096) + 4096;
          if (begin == 0 && progress) progress(all, rows);  // block 0 runs on the calling thread
        }
      }
    });
    if (progress) progress(rows, rows);
  }
  return union_rows(poses, n, kk, nearest, shards, exchange);
}

double exact_median_similarity(const float* poses, std::int64_t n, int threads) {
  // Each pass recomputes a row's pairs (the vector kernels, pose_similarity's bits) into the
  // thread's scratch: no n x n matrix.
  const std::vector<float> blocks = pose_blocks(poses, n);
  return triangle_median<float>(n, threads, [&](std::int64_t i, std::vector<float>& row) {
    row.resize(static_cast<std::size_t>(n));
    similarity_rows(poses, blocks.data(), n, i, 1, row.data());
    return row.data() + i + 1;
  });
}

MedianEstimate median_similarity(const float* poses, std::int64_t n, int threads,
                                 std::int64_t max_exact_pairs, std::int64_t sample_pairs) {
  MedianEstimate out;
  const std::int64_t all = n < 2 ? 0 : n * (n - 1) / 2;
  if (all <= max_exact_pairs || sample_pairs < 2) {
    out.median = out.low = out.high = exact_median_similarity(poses, n, threads);
    out.pairs = all;
    return out;
  }
  std::vector<float> values(static_cast<std::size_t>(sample_pairs));
  parallel_blocks(sample_pairs, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t p = begin; p < end; ++p) {
      const std::uint64_t h = mix(static_cast<std::uint64_t>(p) * 2 + 1);
      const std::uint64_t h2 = mix(static_cast<std::uint64_t>(p) * 2 + 2);
      const auto i = static_cast<std::int64_t>(h % static_cast<std::uint64_t>(n));
      auto j = static_cast<std::int64_t>(h2 % static_cast<std::uint64_t>(n - 1));
      if (j >= i) ++j;
      values[p] = pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats);
    }
  });
  out.exact = false;
  out.pairs = sample_pairs;
  out.median = middle_of(values);
  // Ranks m/2 -+ 3.29 sqrt(m)/2 of the sample bracket the median of all pairs with 99.9 %.
  const double half_width = 3.29 * std::sqrt(static_cast<double>(sample_pairs)) / 2;
  const auto rank = [&](double r) {
    const auto q =
        static_cast<std::ptrdiff_t>(std::clamp(r, 0.0, static_cast<double>(sample_pairs - 1)));
    std::nth_element(values.begin(), values.begin() + q, values.end());
    return static_cast<double>(values[q]);
  };
  out.low = rank(static_cast<double>(sample_pairs) / 2 - half_width);
  out.high = rank(static_cast<double>(sample_pairs) / 2 + half_width);
  return out;
}

}  // namespace posetree
