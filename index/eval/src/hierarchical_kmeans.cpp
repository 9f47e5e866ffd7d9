#include "posetree/eval/hierarchical_kmeans.h"

#include <algorithm>
#include <numeric>
#include <random>

namespace posetree {
namespace {

double squared(const float* a, const float* b, int dim) {
  double s = 0;
  for (int k = 0; k < dim; ++k) s += (a[k] - b[k]) * static_cast<double>(a[k] - b[k]);
  return s;
}

// 2-means of `members`; returns the assignment (true: second cluster).
std::vector<char> two_means(const std::vector<float>& x, int dim, const std::vector<int>& members,
                            std::mt19937_64& rng) {
  const std::size_t m = members.size();
  const float* p = x.data();
  std::vector<double> centre[2] = {std::vector<double>(dim), std::vector<double>(dim)};
  // k-means++: the first centre at random, the second by squared-distance weighting.
  const int first = members[std::uniform_int_distribution<std::size_t>(0, m - 1)(rng)];
  std::vector<double> w(m);
  for (std::size_t i = 0; i < m; ++i) w[i] = squared(p + members[i] * dim, p + first * dim, dim);
  const double total = std::accumulate(w.begin(), w.end(), 0.0);
  int second = members[(std::distance(w.begin(), std::max_element(w.begin(), w.end())))];
  if (total > 0) second = members[std::discrete_distribution<std::size_t>(w.begin(), w.end())(rng)];
  for (int k = 0; k < dim; ++k)
    centre[0][k] = p[first * dim + k], centre[1][k] = p[second * dim + k];
  std::vector<char> in(m, 0);
  for (int iter = 0; iter < 50; ++iter) {
    bool changed = false;
    for (std::size_t i = 0; i < m; ++i) {
      const float* v = p + members[i] * dim;
      double d0 = 0, d1 = 0;
      for (int k = 0; k < dim; ++k) {
        d0 += (v[k] - centre[0][k]) * (v[k] - centre[0][k]);
        d1 += (v[k] - centre[1][k]) * (v[k] - centre[1][k]);
      }
      const char c = d1 < d0;
      changed = changed || c != in[i];
      in[i] = c;
    }
    if (!changed && iter > 0) break;
    std::size_t count[2] = {0, 0};
    for (auto& c : centre) std::fill(c.begin(), c.end(), 0.0);
    for (std::size_t i = 0; i < m; ++i) {
      ++count[static_cast<int>(in[i])];
      for (int k = 0; k < dim; ++k) centre[static_cast<int>(in[i])][k] += p[members[i] * dim + k];
    }
    for (int c = 0; c < 2; ++c) {
      for (int k = 0; k < dim && count[c] > 0; ++k) centre[c][k] /= static_cast<double>(count[c]);
    }
  }
  return in;
}

// Node id of the hierarchy over `members`; leaves are the member indices themselves.
int build(const std::vector<float>& x, int dim, std::vector<int> members, std::mt19937_64& rng,
          UnrootedTree& t) {
  if (members.size() == 1) return members[0];
  std::vector<char> side = two_means(x, dim, members, rng);
  std::vector<int> a, b;
  for (std::size_t i = 0; i < members.size(); ++i) (side[i] ? b : a).push_back(members[i]);
  if (a.empty() || b.empty()) {  // identical points: any split is as good
    a.assign(members.begin(), members.begin() + static_cast<std::ptrdiff_t>(members.size() / 2));
    b.assign(members.begin() + static_cast<std::ptrdiff_t>(members.size() / 2), members.end());
  }
  const int left = build(x, dim, std::move(a), rng, t);
  const int right = build(x, dim, std::move(b), rng, t);
  const int node = t.node_count++;
  t.edges.push_back({node, left});
  t.edges.push_back({node, right});
  return node;
}

}  // namespace

UnrootedTree hierarchical_kmeans_tree(const std::vector<float>& points, int dim,
                                      std::uint64_t seed) {
  UnrootedTree t;
  const int n = static_cast<int>(points.size() / dim);
  t.leaf_count = n;
  t.node_count = n;
  if (n < 2) return t;
  std::mt19937_64 rng(seed);
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  const int root = build(points, dim, all, rng, t);
  // Unroot: the root's two edges become one edge between its children.
  std::vector<int> children;
  for (std::size_t e = t.edges.size(); e-- > 0;) {
    if (t.edges[e][0] == root) {
      children.push_back(t.edges[e][1]);
      t.edges.erase(t.edges.begin() + static_cast<std::ptrdiff_t>(e));
    }
  }
  t.edges.push_back({children[0], children[1]});
  // The root was the last id; the remaining ids stay dense.
  --t.node_count;
  return t;
}

}  // namespace posetree
