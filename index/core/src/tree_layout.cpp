#include "posetree/core/tree_layout.h"

#include <algorithm>
#include <cmath>

namespace posetree {

namespace {

constexpr double kTwoPi = 2 * 3.14159265358979323846;

// The tree hung from its first inner node: parents, breadth-first order, leaves below each node.
struct Hanging {
  int root = 0;
  std::vector<std::vector<int>> adj;
  std::vector<int> parent, order, leaves, depth;
};

Hanging hang(const UnrootedTree& tree) {
  Hanging h;
  h.adj = tree.adjacency();
  h.root = tree.node_count > tree.leaf_count ? tree.leaf_count : 0;
  h.parent.assign(tree.node_count, -1);
  h.leaves.assign(tree.node_count, 0);
  h.depth.assign(tree.node_count, 0);
  h.order = {h.root};
  h.parent[h.root] = h.root;
  for (std::size_t i = 0; i < h.order.size(); ++i) {
    for (int v : h.adj[h.order[i]]) {
      if (h.parent[v] < 0) {
        h.parent[v] = h.order[i];
        h.depth[v] = h.depth[h.order[i]] + 1;
        h.order.push_back(v);
      }
    }
  }
  for (std::size_t i = h.order.size(); i-- > 0;) {
    const int v = h.order[i];
    if (v < tree.leaf_count) h.leaves[v] = 1;
    if (v != h.root) h.leaves[h.parent[v]] += h.leaves[v];
  }
  return h;
}

}  // namespace

std::vector<Point2> radial_leaf_layout(const UnrootedTree& tree) {
  std::vector<Point2> pos(static_cast<std::size_t>(tree.node_count));
  if (tree.node_count < 2) return pos;
  const Hanging h = hang(tree);
  int deepest = 1;
  for (int v = 0; v < tree.leaf_count; ++v) deepest = std::max(deepest, h.depth[v]);
  // Each node owns a run of consecutive leaf slots; its angle is the run's middle.
  std::vector<int> first_slot(tree.node_count, 0);
  for (int v : h.order) {
    int slot = first_slot[v];
    for (int c : h.adj[v]) {
      if (c == h.parent[v]) continue;
      first_slot[c] = slot;
      slot += h.leaves[c];
    }
  }
  const double n = h.leaves[h.root];
  for (int v = 0; v < tree.node_count; ++v) {
    const double angle = kTwoPi * (first_slot[v] + 0.5 * h.leaves[v] - 0.5) / n;
    const double r = v < tree.leaf_count ? 1.0 : static_cast<double>(h.depth[v]) / deepest;
    pos[v] = {r * std::cos(angle), r * std::sin(angle)};
  }
  return pos;
}

std::vector<Point2> equal_angle_layout(const UnrootedTree& tree) {
  std::vector<Point2> pos(static_cast<std::size_t>(tree.node_count));
  if (tree.node_count < 2) return pos;
  const Hanging hung = hang(tree);
  const int root = hung.root;
  const std::vector<std::vector<int>>& adj = hung.adj;
  const std::vector<int>& parent = hung.parent;
  const std::vector<int>& order = hung.order;
  const std::vector<int>& leaves = hung.leaves;
  // Pre-order: each child takes the part of its parent's wedge its leaves are worth.
  std::vector<double> wedge_start(tree.node_count, 0), wedge(tree.node_count, 0);
  wedge[root] = kTwoPi;
  for (int v : order) {
    double start = wedge_start[v];
    for (int c : adj[v]) {
      if (c == parent[v]) continue;
      wedge[c] = wedge[root] * leaves[c] / leaves[root];
      wedge_start[c] = start;
      const double mid = start + wedge[c] / 2;
      pos[c] = {pos[v].x + std::cos(mid), pos[v].y + std::sin(mid)};
      start += wedge[c];
    }
  }
  return pos;
}

}  // namespace posetree
