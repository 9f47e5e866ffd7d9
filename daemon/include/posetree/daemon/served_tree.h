// One browsable tree of a served index, with the tables its requests need, built once at load:
// the top tree, or the tree of one exemplar's members on the level below.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/tree_preorder.h"
#include "posetree/core/unrooted_tree.h"

namespace posetree::daemon {

struct ServedTree {
  UnrootedTree tree;
  int leaf_level = 0;                    // the level of the leaves' exemplars
  std::vector<std::int32_t> leaf_nodes;  // leaf i -> its exemplar's index on leaf_level
  // Hung from `root` for regions: an inner node stands for the leaves below it.
  int root = 0;
  std::vector<int> parent;
  // Leaves below `node` (itself if a leaf): leaf_order[leaf_begin[node] .. leaf_end[node]).
  std::vector<std::int32_t> leaf_order, leaf_begin, leaf_end;
  std::vector<float> layout;  // x, y per node (equal-angle)
  TreePreorder preorder;      // for CenterView's edge counts per request

  int leaf_count() const { return tree.leaf_count; }
  int node_count() const { return tree.node_count; }
};

// The tables of `tree` (valid, or of one leaf and no edges) whose leaf i is exemplar
// leaf_nodes[i] of `leaf_level`.
ServedTree serve_tree(UnrootedTree tree, int leaf_level, std::vector<std::int32_t> leaf_nodes);

}  // namespace posetree::daemon
