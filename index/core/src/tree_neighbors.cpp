#include "posetree/core/tree_neighbors.h"

#include <algorithm>

namespace posetree {

TreeNeighbors tree_neighbors(const UnrootedTree& tree) {
  TreeNeighbors t;
  t.begin.assign(static_cast<std::size_t>(tree.node_count) + 1, 0);
  for (const auto& [u, v] : tree.edges) ++t.begin[u + 1], ++t.begin[v + 1];
  for (std::size_t v = 1; v < t.begin.size(); ++v) t.begin[v] += t.begin[v - 1];
  t.nodes.resize(2 * tree.edges.size());
  std::vector<std::int32_t> next(t.begin.begin(), t.begin.end() - 1);
  for (const auto& [u, v] : tree.edges) t.nodes[next[u]++] = v, t.nodes[next[v]++] = u;
  return t;
}

void edge_counts_from(const TreeNeighbors& tree, std::int32_t from, std::int32_t* counts,
                      std::int32_t* queue) {
  std::fill_n(counts, tree.node_count(), -1);
  counts[from] = 0;
  queue[0] = from;
  for (std::int32_t head = 0, tail = 1; head < tail; ++head) {
    const std::int32_t v = queue[head];
    for (std::int32_t i = tree.begin[v]; i < tree.begin[v + 1]; ++i) {
      const std::int32_t w = tree.nodes[i];
      if (counts[w] < 0) counts[w] = counts[v] + 1, queue[tail++] = w;
    }
  }
}

}  // namespace posetree
