#include "posetree/daemon/served_tree.h"

#include <utility>

#include "posetree/core/tree_layout.h"

namespace posetree::daemon {
namespace {

// Parent of every node with the tree hung from `root`, and the leaves in depth-first order with
// each node's range in it, so that "the leaves below a node" is one contiguous slice.
void hang_tree(const UnrootedTree& tree, int root, std::vector<int>& parent,
               std::vector<std::int32_t>& order, std::vector<std::int32_t>& begin,
               std::vector<std::int32_t>& end) {
  const std::vector<std::vector<int>> adjacency = tree.adjacency();
  const auto n = static_cast<std::size_t>(tree.node_count);
  parent.assign(n, -1);
  begin.assign(n, 0);
  end.assign(n, 0);
  order.clear();
  std::vector<std::pair<int, std::size_t>> stack = {{root, 0}};  // node, next neighbour
  begin[root] = 0;
  if (root < tree.leaf_count) order.push_back(root);
  while (!stack.empty()) {
    auto& [node, next] = stack.back();
    if (next < adjacency[node].size()) {
      const int child = adjacency[node][next++];
      if (child == parent[node]) continue;
      parent[child] = node;
      begin[child] = static_cast<std::int32_t>(order.size());
      if (child < tree.leaf_count && child != root) order.push_back(child);
      stack.emplace_back(child, 0);
    } else {
      end[node] = static_cast<std::int32_t>(order.size());
      stack.pop_back();
    }
  }
}

}  // namespace

ServedTree serve_tree(UnrootedTree tree, int leaf_level, std::vector<std::int32_t> leaf_nodes) {
  ServedTree s;
  s.tree = std::move(tree);
  s.leaf_level = leaf_level;
  s.leaf_nodes = std::move(leaf_nodes);
  const UnrootedTree& t = s.tree;
  s.root = t.node_count > t.leaf_count ? t.leaf_count : 0;
  if (t.node_count > 0) {
    hang_tree(t, s.root, s.parent, s.leaf_order, s.leaf_begin, s.leaf_end);
    s.preorder = tree_preorder(t, s.root);
  }
  if (t.node_count == 1) {
    s.layout = {0.0f, 0.0f};  // one leaf, drawn at the centre
    return s;
  }
  const std::vector<Point2> points = equal_angle_layout(t);
  s.layout.reserve(2 * points.size());
  for (const Point2& p : points) {
    s.layout.push_back(static_cast<float>(p.x));
    s.layout.push_back(static_cast<float>(p.y));
  }
  return s;
}

}  // namespace posetree::daemon
