// Affinity Propagation on a k-nearest-neighbour similarity graph, for n beyond dense matrices.
#pragma once

#include <cstdint>
#include <string>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/similarity_graph.h"
#include "posetree/core/result.h"

namespace posetree {

// AP where absent edges have similarity -inf (Frey & Dueck's sparse form): the dense updates
// restricted to the graph's edges plus the diagonal, double messages, scikit-learn's convergence
// test. Exemplars are then refined and assigned as scikit-learn does, with exact similarities
// to every exemplar. `poses` are those the graph was built from; options.messages is ignored.
// With options.exchange, `graph` is this rank's shard (knn_similarity_graph_shard) and every rank
// calls this together: responsibilities stay with their rows, each column's total is added by
// its owner in row order from the r the other ranks send, and the totals go back, so the labels
// are those of one process for any number of ranks. The noise is a hash of each global edge.
Result<ApResult> sparse_affinity_propagation(const float* poses, const SimilarityGraph& graph,
                                             const ApOptions& options);

// Checks the poses, takes the median (median_similarity: exact up to 2^29 pairs, n of about
// 32k, else over 2^24 sampled pairs), builds the k-nearest-neighbour graph (a vantage-point
// tree, exact), runs sparse AP; with options.exchange, over every rank's share of the rows.
// `median`, when given, receives how the median was taken.
Result<ApResult> abstract_poses_sparse(const float* poses, std::int64_t n, int k,
                                       const ApOptions& options,
                                       const std::string& source = "poses",
                                       MedianEstimate* median = nullptr);

}  // namespace posetree
