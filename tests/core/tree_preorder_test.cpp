// Edge counts by one preorder pass against a plain breadth-first search, on seeded random trees.
#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "posetree/core/tree_preorder.h"

using namespace posetree;

namespace {

// A random unrooted binary tree over n leaves: each new leaf splits a random edge.
UnrootedTree random_tree(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  UnrootedTree t;
  t.leaf_count = n;
  t.node_count = 2 * n - 2;
  int inner = n;
  t.edges = {{0, inner}, {1, inner}, {2, inner}};
  ++inner;
  for (int leaf = 3; leaf < n; ++leaf) {
    const std::size_t e = std::uniform_int_distribution<std::size_t>(0, t.edges.size() - 1)(rng);
    const auto [u, v] = t.edges[e];
    t.edges[e] = {u, inner};
    t.edges.push_back({inner, v});
    t.edges.push_back({inner, leaf});
    ++inner;
  }
  return t;
}

}  // namespace

TEST_CASE("edge counts from a preorder pass equal a breadth-first search", "[tree]") {
  int checked = 0;
  for (const int n : {3, 4, 5, 17, 200}) {
    for (std::uint32_t seed = 1; seed <= 3; ++seed) {
      const UnrootedTree t = random_tree(n, seed);
      REQUIRE(validate_tree(t).ok());
      for (const int root : {0, n, t.node_count - 1}) {
        const TreePreorder p = tree_preorder(t, root);
        REQUIRE(p.size() == t.node_count);
        CHECK(p.position[root] == 0);
        std::vector<std::int32_t> counts(p.size()), path(p.size());
        int differ = 0;
        for (int from = 0; from < t.node_count; ++from) {
          edge_counts_from(p, from, counts.data(), path.data());
          const std::vector<int> bfs = t.edge_counts_from(from);
          for (int v = 0; v < t.node_count; ++v) differ += counts[p.position[v]] != bfs[v];
          ++checked;
        }
        CHECK(differ == 0);
      }
    }
  }
  CHECK(checked > 3000);
}
