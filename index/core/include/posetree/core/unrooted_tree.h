// An unrooted binary tree whose leaves are taxa 0..n-1 (the exemplars), with its checks and I/O.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

struct UnrootedTree {
  int leaf_count = 0;  // nodes 0..leaf_count-1 are the leaves
  int node_count = 0;  // internal nodes are leaf_count..node_count-1
  std::vector<std::array<int, 2>> edges;

  std::vector<std::vector<int>> adjacency() const;
  // Edge counts from `node` to every node (breadth-first search).
  std::vector<int> edge_counts_from(int node) const;
  // Leaf-to-leaf edge counts, leaf_count x leaf_count row-major.
  std::vector<int> leaf_distances() const;
};

// n leaves, 2n - 2 nodes, 2n - 3 edges, connected, no cycle, leaves of degree 1, inner of degree 3.
Status validate_tree(const UnrootedTree& tree);

// Newick text with leaves named by `labels` (rooted for writing at the first inner node).
std::string to_newick(const UnrootedTree& tree, const std::vector<std::int64_t>& labels);

// A tree with its leaves' labels, as read from Newick.
struct LabelledTree {
  UnrootedTree tree;
  std::vector<std::int64_t> labels;  // label of leaf i
};

// Parses a binary Newick tree with integer leaf labels (branch lengths are ignored); a rooted
// tree is unrooted. Errors name `path` and the character offset.
Result<LabelledTree> parse_newick(std::string_view text, const std::string& path);

// Whether the tree displays ab|cd: the paths a-b and c-d share no node.
bool displays_quartet(const std::vector<int>& leaf_distances, int n, int a, int b, int c, int d);

}  // namespace posetree
