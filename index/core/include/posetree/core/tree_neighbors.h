// The tree's adjacency in two flat arrays, and edge counts by breadth-first search into
// caller-owned buffers: what the daemon's CenterView computes per request without allocating.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

// Node v's neighbours are nodes[begin[v] .. begin[v + 1]).
struct TreeNeighbors {
  std::vector<std::int32_t> begin;  // node_count + 1 entries
  std::vector<std::int32_t> nodes;  // two per edge
  std::int32_t node_count() const { return static_cast<std::int32_t>(begin.size()) - 1; }
};

// The flat adjacency of `tree` (any edge list; nodes 0..node_count-1).
TreeNeighbors tree_neighbors(const UnrootedTree& tree);

// Edge counts from node `from` to every node into counts[0..node_count), with `queue`
// (node_count entries) as scratch; no allocation. Nodes not connected to `from` get -1.
void edge_counts_from(const TreeNeighbors& tree, std::int32_t from, std::int32_t* counts,
                      std::int32_t* queue);

}  // namespace posetree
