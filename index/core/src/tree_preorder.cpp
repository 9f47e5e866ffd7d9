#include "posetree/core/tree_preorder.h"

#include <utility>

namespace posetree {

TreePreorder tree_preorder(const UnrootedTree& tree, int root) {
  const std::vector<std::vector<int>> adjacency = tree.adjacency();
  TreePreorder t;
  t.position.assign(static_cast<std::size_t>(tree.node_count), -1);
  t.parent.reserve(static_cast<std::size_t>(tree.node_count));
  std::vector<std::pair<int, std::int32_t>> stack = {{root, -1}};  // node, its parent's position
  while (!stack.empty()) {
    const auto [node, parent] = stack.back();
    stack.pop_back();
    t.position[node] = t.size();
    t.parent.push_back(parent);
    // Pushed in reverse, so children are visited in adjacency order.
    for (auto n = adjacency[node].rbegin(); n != adjacency[node].rend(); ++n) {
      if (t.position[*n] < 0) stack.emplace_back(*n, t.position[node]);
    }
  }
  return t;
}

void edge_counts_from(const TreePreorder& tree, std::int32_t from, std::int32_t* counts,
                      std::int32_t* path) {
  // The path from `from` up to the root, whose counts are its steps; every other node is one
  // more than its parent, which comes before it in preorder.
  std::int32_t length = 0;
  for (std::int32_t p = tree.position[from]; p >= 0; p = tree.parent[p]) path[length++] = p;
  for (std::int32_t j = 0; j < length; ++j) counts[path[j]] = j;
  std::int32_t next = length - 2;  // path[length - 1] is the root, at position 0
  for (std::int32_t i = 1; i < tree.size(); ++i) {
    if (next >= 0 && path[next] == i) {
      --next;
      continue;
    }
    counts[i] = counts[tree.parent[i]] + 1;
  }
}

}  // namespace posetree
