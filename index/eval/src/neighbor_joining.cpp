#include "posetree/eval/neighbor_joining.h"

#include <limits>

namespace posetree {

UnrootedTree neighbor_joining_tree(const std::vector<double>& distances, int n) {
  UnrootedTree tree;
  tree.leaf_count = n;
  if (n < 2) return tree;
  if (n == 2) {
    tree.node_count = 2;
    tree.edges = {{0, 1}};
    return tree;
  }
  // Active clusters: tree node ids with their distance rows (grown as clusters join).
  std::vector<int> node(n);
  std::vector<std::vector<double>> d(n, std::vector<double>(n));
  for (int i = 0; i < n; ++i) {
    node[i] = i;
    for (int j = 0; j < n; ++j) d[i][j] = distances[static_cast<std::size_t>(i) * n + j];
  }
  int next = n;
  while (node.size() > 3) {
    const int r = static_cast<int>(node.size());
    std::vector<double> sum(r, 0);
    for (int i = 0; i < r; ++i) {
      for (int j = 0; j < r; ++j) sum[i] += d[i][j];
    }
    // The pair minimizing Q(i, j) = (r - 2) d(i, j) - sum_i - sum_j joins first.
    int bi = 0, bj = 1;
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < r; ++i) {
      for (int j = i + 1; j < r; ++j) {
        const double q = (r - 2) * d[i][j] - sum[i] - sum[j];
        if (q < best) best = q, bi = i, bj = j;
      }
    }
    const int joined = next++;
    tree.edges.push_back({joined, node[bi]});
    tree.edges.push_back({joined, node[bj]});
    std::vector<double> row(r);
    for (int k = 0; k < r; ++k) row[k] = 0.5 * (d[bi][k] + d[bj][k] - d[bi][bj]);
    // The new cluster replaces bi; bj is removed.
    for (int k = 0; k < r; ++k) d[bi][k] = d[k][bi] = row[k];
    d[bi][bi] = 0;
    node[bi] = joined;
    node.erase(node.begin() + bj);
    d.erase(d.begin() + bj);
    for (std::vector<double>& rowk : d) rowk.erase(rowk.begin() + bj);
  }
  const int centre = next++;
  for (int v : node) tree.edges.push_back({centre, v});
  tree.node_count = next;
  return tree;
}

}  // namespace posetree
