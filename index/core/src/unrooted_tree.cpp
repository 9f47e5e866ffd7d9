#include "posetree/core/unrooted_tree.h"

namespace posetree {

std::vector<std::vector<int>> UnrootedTree::adjacency() const {
  std::vector<std::vector<int>> adj(node_count);
  for (const auto& [u, v] : edges) {
    adj[u].push_back(v);
    adj[v].push_back(u);
  }
  return adj;
}

std::vector<int> UnrootedTree::edge_counts_from(int node) const {
  const std::vector<std::vector<int>> adj = adjacency();
  std::vector<int> dist(node_count, -1);
  std::vector<int> queue = {node};
  dist[node] = 0;
  for (std::size_t i = 0; i < queue.size(); ++i) {
    for (int v : adj[queue[i]]) {
      if (dist[v] < 0) dist[v] = dist[queue[i]] + 1, queue.push_back(v);
    }
  }
  return dist;
}

std::vector<int> UnrootedTree::leaf_distances() const {
  const std::vector<std::vector<int>> adj = adjacency();
  std::vector<int> out(static_cast<std::size_t>(leaf_count) * leaf_count);
  std::vector<int> dist(node_count);
  std::vector<int> queue;
  for (int s = 0; s < leaf_count; ++s) {
    std::fill(dist.begin(), dist.end(), -1);
    queue.assign(1, s);
    dist[s] = 0;
    for (std::size_t i = 0; i < queue.size(); ++i) {
      for (int v : adj[queue[i]]) {
        if (dist[v] < 0) dist[v] = dist[queue[i]] + 1, queue.push_back(v);
      }
    }
    for (int t = 0; t < leaf_count; ++t)
      out[static_cast<std::size_t>(s) * leaf_count + t] = dist[t];
  }
  return out;
}

Status validate_tree(const UnrootedTree& t) {
  const int n = t.leaf_count;
  if (n < 2) return Error{"tree: fewer than 2 leaves"};
  const int want_nodes = n == 2 ? 2 : 2 * n - 2;
  if (t.node_count != want_nodes) {
    return Error{"tree: " + std::to_string(t.node_count) + " nodes, expected " +
                 std::to_string(want_nodes)};
  }
  if (static_cast<int>(t.edges.size()) != want_nodes - 1) {
    return Error{"tree: " + std::to_string(t.edges.size()) + " edges, expected " +
                 std::to_string(want_nodes - 1)};
  }
  for (const auto& [u, v] : t.edges) {
    if (u < 0 || v < 0 || u >= t.node_count || v >= t.node_count || u == v)
      return Error{"tree: bad edge"};
  }
  const std::vector<int> dist = t.edge_counts_from(0);
  for (int v = 0; v < t.node_count; ++v) {
    if (dist[v] < 0) return Error{"tree: node " + std::to_string(v) + " is not connected"};
  }
  // Connected with nodes - 1 edges: no cycle.
  const std::vector<std::vector<int>> adj = t.adjacency();
  for (int v = 0; v < t.node_count; ++v) {
    const std::size_t want = v < n ? 1 : 3;
    if (adj[v].size() != want) {
      return Error{"tree: node " + std::to_string(v) + " has degree " +
                   std::to_string(adj[v].size())};
    }
  }
  return Ok{};
}

std::string to_newick(const UnrootedTree& t, const std::vector<std::int64_t>& labels) {
  const std::vector<std::vector<int>> adj = t.adjacency();
  if (t.leaf_count == 2) {
    return "(" + std::to_string(labels[0]) + "," + std::to_string(labels[1]) + ");";
  }
  std::string out;
  // Iterative depth-first walk (trees may be deep): emit "(" on entry, ")" on exit.
  struct Frame {
    int node, parent;
    std::size_t next;
  };
  std::vector<Frame> stack = {{t.leaf_count, -1, 0}};
  out += "(";
  while (!stack.empty()) {
    Frame& f = stack.back();
    if (f.next < adj[f.node].size()) {
      const int child = adj[f.node][f.next++];
      if (child == f.parent) continue;
      if (out.back() != '(') out += ",";
      if (child < t.leaf_count) {
        out += std::to_string(labels[child]);
      } else {
        out += "(";
        stack.push_back({child, f.node, 0});
      }
    } else {
      out += ")";
      stack.pop_back();
    }
  }
  return out + ";";
}

bool displays_quartet(const std::vector<int>& dist, int n, int a, int b, int c, int d) {
  const auto D = [&](int x, int y) { return dist[static_cast<std::size_t>(x) * n + y]; };
  // Four-point condition on edge counts: ab|cd iff d(a,b) + d(c,d) is strictly the smallest sum.
  const int ab = D(a, b) + D(c, d);
  return ab < D(a, c) + D(b, d) && ab < D(a, d) + D(b, c);
}

}  // namespace posetree
