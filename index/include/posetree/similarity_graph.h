// The sparse side of the abstraction stage: each pose's nearest poses, and the exact median
// similarity, computed without ever holding the n x n matrix.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

// A symmetric graph of similarities in CSR form: row i's neighbours sorted by index, no self edge.
struct SimilarityGraph {
  std::int64_t n = 0;
  std::vector<std::int64_t> row_begin;  // n + 1 offsets into column / similarity
  std::vector<std::int64_t> column;
  std::vector<float> similarity;  // pose_similarity(i, column[e])
};

// Edge (i, j) when j is among i's k most similar poses or i among j's (ties: lower index first).
// Brute force over all pairs, rows over threads: O(n^2) time, O(n k) memory.
SimilarityGraph knn_similarity_graph(const float* poses, std::int64_t n, int k, int threads);

// The median over all pairs i < j of pose_similarity, exactly as off_diagonal_median computes it
// on the dense matrix: a histogram pass finds the middle values' bins, a second pass collects them.
double exact_median_similarity(const float* poses, std::int64_t n, int threads);

}  // namespace posetree
