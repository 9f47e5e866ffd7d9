// The sparse side of the abstraction stage: each pose's nearest poses, and the exact median
// similarity, computed without ever holding the n x n matrix.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

// A symmetric graph of similarities in CSR form: row i's neighbours sorted by index, no self edge.
// Sharded over ranks, a rank holds the rows [first_row, first_row + rows()) of all n.
struct SimilarityGraph {
  std::int64_t n = 0;
  std::int64_t first_row = 0;
  std::vector<std::int64_t> row_begin;  // rows() + 1 offsets into column / similarity
  std::vector<std::int64_t> column;     // global pose indices
  std::vector<float> similarity;        // pose_similarity(i, column[e])
  RowShards shards;                     // every rank's rows ({0, n} on one process)
  std::int64_t pairs_sent = 0;          // reverse kNN pairs this rank sent to others to build it
  std::int64_t rows() const { return static_cast<std::int64_t>(row_begin.size()) - 1; }
};

// Edge (i, j) when j is among i's k most similar poses or i among j's (ties: lower index first).
// Exact, through a vantage-point tree (pose_vp_tree.h): about n log n distance evaluations to
// build and, on motion capture, a small share of n per query. Rows over threads; O(n k) memory.
// `progress`, when set, gets (rows done, n) from the calling thread every 4096 of its rows.
SimilarityGraph knn_similarity_graph(
    const float* poses, std::int64_t n, int k, int threads,
    const std::function<void(std::int64_t, std::int64_t)>& progress = nullptr);

// This rank's rows of the same graph, the other ranks' built by them at the same time: each
// queries its own rows against a tree over all poses (every rank holds them), and the reverse
// edges go to their rows' owners in one exchange. Equal, row for row, to the graph above.
SimilarityGraph knn_similarity_graph_shard(
    const float* poses, std::int64_t n, int k, int threads, const RowShards& shards,
    RankExchange& exchange,
    const std::function<void(std::int64_t, std::int64_t)>& progress = nullptr);

// The same graph by a scan of all pairs, O(n^2): the reference the tree is tested against.
SimilarityGraph knn_similarity_graph_brute_force(const float* poses, std::int64_t n, int k,
                                                 int threads);

// The median over all pairs i < j of pose_similarity, exactly as off_diagonal_median computes it
// on the dense matrix: two passes over all pairs (a radix selection on the distances' bits), no
// n x n matrix. O(n^2) time: about a minute at n = 26k on two cores.
double exact_median_similarity(const float* poses, std::int64_t n, int threads);

// The preference's median where the exact one would take too long.
struct MedianEstimate {
  double median = 0;
  bool exact = true;
  std::int64_t pairs = 0;  // pairs it was taken over
  // A distribution-free 99.9 % confidence interval for the median of all pairs (order statistics
  // of the sample, ranks m/2 -+ 3.29 sqrt(m)/2); low == high == median when exact.
  double low = 0, high = 0;
};

// Exact (exact_median_similarity) while n(n-1)/2 <= max_exact_pairs; beyond, the exact median
// of `sample_pairs` pairs (i, j), i != j, drawn uniformly with a fixed seed (the same for any
// thread count): its rank in all pairs is off by about 0.5/sqrt(sample_pairs) of the pairs (1.2e-4
// for the default 2^24), and `low`/`high` bound the true median.
MedianEstimate median_similarity(const float* poses, std::int64_t n, int threads,
                                 std::int64_t max_exact_pairs = std::int64_t{1} << 29,
                                 std::int64_t sample_pairs = std::int64_t{1} << 24);

}  // namespace posetree
