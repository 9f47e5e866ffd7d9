// The tree hung from a node with its nodes in depth-first preorder, so that the edge counts from
// one node to every node take one forward pass into a caller-owned buffer (no allocation): what
// the daemon's CenterView computes per request.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

// Positions are preorder ranks: the root is at 0 and every parent comes before its children.
struct TreePreorder {
  std::vector<std::int32_t> position;  // per node, its position
  std::vector<std::int32_t> parent;    // per position, the parent's position (-1 at the root)
  std::int32_t size() const { return static_cast<std::int32_t>(parent.size()); }
};

// The preorder of a valid tree (validate_tree) hung from `root`.
TreePreorder tree_preorder(const UnrootedTree& tree, int root);

// Edge counts from node `from` to every node, by position: counts[tree.position[v]] for node v.
// `path` is scratch; both buffers hold tree.size() entries.
void edge_counts_from(const TreePreorder& tree, std::int32_t from, std::int32_t* counts,
                      std::int32_t* path);

}  // namespace posetree
