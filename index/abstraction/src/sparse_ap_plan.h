// Who sends what in sharded sparse AP: fixed by the graph, so built once before the iterations.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/abstraction/similarity_graph.h"

namespace posetree {

// For this rank's rows [lo, hi) of the graph (local edge e: row i, column k = column[e]).
// Responsibilities: column k's total needs r(i, k) for every row i with an edge to k; by symmetry
// those rows are row k's neighbours, in order. The r of a remote column's edges is sent to its
// owner, ordered by (column, row), and lands after this rank's own edges' r.
struct SparseApPlan {
  std::int64_t edges = 0;  // this rank's edges
  // r(i, k) for column k's e-th row (e over row k's edges): an index into r (own edges first,
  // then the received ones), so the total adds them in row order as on one process.
  std::vector<std::int64_t> column_source;
  std::vector<std::int64_t> r_out;              // local edges to send, grouped by rank
  std::vector<std::int64_t> r_out_at, r_in_at;  // ranks + 1 offsets (items) out and in
  // Column totals: this rank's own first (hi - lo), then received ones; each edge's total.
  std::vector<std::int64_t> edge_total;
  std::vector<std::int64_t> total_out;                  // own columns (local) to send, by rank
  std::vector<std::int64_t> total_out_at, total_in_at;  // ranks + 1 offsets
};

SparseApPlan plan_sparse_ap(const SimilarityGraph& g, int rank, int ranks);

}  // namespace posetree
