#include "posetree/tree/quartet_maxcut.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace posetree {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Good and bad edge weights of one subproblem, over local taxon indices.
struct CutGraph {
  int m = 0;
  std::vector<float> good, bad;  // m x m, symmetric
  double total_good = 0;
};

CutGraph build_graph(const std::vector<int>& taxa, const std::vector<Quartet>& quartets,
                     std::vector<int>& local) {
  CutGraph g;
  g.m = static_cast<int>(taxa.size());
  g.good.assign(static_cast<std::size_t>(g.m) * g.m, 0);
  g.bad.assign(static_cast<std::size_t>(g.m) * g.m, 0);
  for (int i = 0; i < g.m; ++i) local[taxa[i]] = i;
  const auto add = [&](std::vector<float>& w, int x, int y, float v) {
    w[static_cast<std::size_t>(local[x]) * g.m + local[y]] += v;
    w[static_cast<std::size_t>(local[y]) * g.m + local[x]] += v;
  };
  for (const Quartet& q : quartets) {
    add(g.bad, q.a, q.b, q.w);
    add(g.bad, q.c, q.d, q.w);
    add(g.good, q.a, q.c, q.w);
    add(g.good, q.a, q.d, q.w);
    add(g.good, q.b, q.c, q.w);
    add(g.good, q.b, q.d, q.w);
    g.total_good += 4.0 * q.w;
  }
  return g;
}

// Rank-2 (circle) relaxation of max-cut of W = good - alpha * bad by coordinate ascent.
void embed(const CutGraph& g, double alpha, int sweeps, std::vector<double>& theta) {
  const int m = g.m;
  std::vector<double> cos_t(m), sin_t(m);
  for (int j = 0; j < m; ++j) cos_t[j] = std::cos(theta[j]), sin_t[j] = std::sin(theta[j]);
  for (int s = 0; s < sweeps; ++s) {
    double moved = 0;
    for (int i = 0; i < m; ++i) {
      double re = 0, im = 0;
      const float* gr = &g.good[static_cast<std::size_t>(i) * m];
      const float* br = &g.bad[static_cast<std::size_t>(i) * m];
      for (int j = 0; j < m; ++j) {
        const double w = gr[j] - alpha * br[j];
        re += w * cos_t[j];
        im += w * sin_t[j];
      }
      if (re == 0 && im == 0) continue;
      // Cutting maximally means pointing away from the weighted sum of the others.
      const double best = std::atan2(-im, -re);
      moved = std::max(moved, std::abs(std::remainder(best - theta[i], 2 * kPi)));
      theta[i] = best;
      cos_t[i] = std::cos(best);
      sin_t[i] = std::sin(best);
    }
    if (moved < 1e-6) break;
  }
}

double weight(const CutGraph& g, double alpha, int i, int j) {
  const std::size_t k = static_cast<std::size_t>(i) * g.m + j;
  return g.good[k] - alpha * g.bad[k];
}

// Best half-plane rounding of the embedding, then single-taxon moves; sides keep >= 2 taxa.
double round_cut(const CutGraph& g, double alpha, const std::vector<double>& theta,
                 std::vector<char>& side) {
  const int m = g.m;
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return theta[a] < theta[b]; });
  std::vector<char> in(m, 0);
  // gain[i]: change of the cut value when taxon i changes side.
  std::vector<double> gain(m, 0);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) gain[i] += j == i ? 0 : weight(g, alpha, i, j);
  }
  double value = 0;
  int count = 0;
  auto flip = [&](int i) {
    value += gain[i];
    in[i] = !in[i];
    count += in[i] ? 1 : -1;
    gain[i] = -gain[i];
    for (int j = 0; j < m; ++j) {
      // An edge to a taxon now on j's side would be cut by flipping j, one now across uncut.
      if (j != i) gain[j] += (in[j] == in[i] ? 2 : -2) * weight(g, alpha, i, j);
    }
  };
  double best = -1e300;
  std::vector<char> best_side;
  int end = 0;  // taxa order[start..end) (cyclic) form the half-plane
  for (int start = 0; start < m; ++start) {
    if (start > 0 && in[order[start - 1]]) flip(order[start - 1]);
    if (end < start) end = start;
    while (end < start + m) {
      const int t = order[end % m];
      const double gap = theta[t] - theta[order[start]] + (end >= m ? 2 * kPi : 0);
      if (gap >= kPi) break;
      if (!in[t]) flip(t);
      ++end;
    }
    if (count >= 2 && count <= m - 2 && value > best) {
      best = value;
      best_side = in;
    }
  }
  if (best_side.empty()) return -1e300;
  // Local search from the best rounding.
  std::fill(in.begin(), in.end(), 0);
  std::fill(gain.begin(), gain.end(), 0);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) gain[i] += j == i ? 0 : weight(g, alpha, i, j);
  }
  value = 0;
  count = 0;
  for (int i = 0; i < m; ++i) {
    if (best_side[i]) flip(i);
  }
  for (bool improved = true; improved;) {
    improved = false;
    for (int i = 0; i < m; ++i) {
      const int after = count + (in[i] ? -1 : 1);
      if (gain[i] > 1e-9 && after >= 2 && after <= m - 2) flip(i), improved = true;
    }
  }
  side = in;
  return value;
}

struct Builder {
  MaxCutOptions options;
  std::vector<int> local;  // global taxon id -> index in the current subproblem
  int next_node = 0;       // next id for an artificial taxon or an inner node
  std::int64_t cuts_done = 0;
  std::int64_t cuts_total = 0;  // n - 3: a cut of m taxa leaves subproblems of m1 + 1 and m2 + 1
  // For the time left, a cut of m taxa weighs m^2 and a subproblem still to cut 2 m^2 (itself
  // and, split evenly, all below it): the work done, the cut under way, the subproblems waiting.
  double done_work = 0;
  double cutting = 0;  // m^2 of the cut under way, 0 between cuts
  double waiting = 0;  // sum of m^2 over subproblems of more than 3 taxa not yet begun

  void report(double part_of_cut = 0) const {
    if (!options.progress) return;
    const double done = done_work + part_of_cut * cutting;
    const double total = done_work + 2 * cutting + 2 * waiting;
    options.progress(
        TreeProgress{"wqmc: cuts", cuts_done, cuts_total, total > 0 ? done / total : 1});
  }
  static double weight(std::size_t taxa) { return taxa > 3 ? static_cast<double>(taxa) * taxa : 0; }

  // The cut of `taxa` with the largest alpha whose max-cut of good - alpha * bad stays positive.
  std::vector<char> best_cut(const std::vector<int>& taxa, const std::vector<Quartet>& quartets) {
    const CutGraph g = build_graph(taxa, quartets, local);
    const int m = g.m;
    std::mt19937_64 rng(options.seed ^
                        (static_cast<std::uint64_t>(taxa[0]) * 0x9e3779b97f4a7c15ULL) ^
                        static_cast<std::uint64_t>(m));
    std::uniform_real_distribution<double> angle(-kPi, kPi);
    std::vector<double> theta(m);
    for (double& t : theta) t = angle(rng);
    std::vector<char> side, best;
    if (g.total_good > 0) {
      double lo = 0, hi = 8;
      for (int step = 0; step < options.alpha_steps; ++step) {
        const double alpha = step == 0 ? 0.0 : 0.5 * (lo + hi);
        embed(g, alpha, options.sweeps, theta);
        if (round_cut(g, alpha, theta, side) > 1e-9) {
          best = side;
          lo = alpha;
        } else {
          hi = alpha;
        }
        report(static_cast<double>(step + 1) / options.alpha_steps);
      }
    }
    if (best.empty()) {  // no constraint left: any split with two taxa a side is consistent
      best.assign(m, 0);
      for (int i = 0; i < m / 2; ++i) best[i] = 1;
    }
    return best;
  }

  // Edges of a tree over `taxa` (leaf ids), inner nodes numbered from next_node.
  std::vector<std::array<int, 2>> build(const std::vector<int>& taxa,
                                        std::vector<Quartet> quartets) {
    if (taxa.size() <= 3) {
      if (taxa.size() == 2) return {{taxa[0], taxa[1]}};
      const int centre = next_node++;
      std::vector<std::array<int, 2>> star;
      for (int t : taxa) star.push_back({centre, t});
      return star;
    }
    waiting -= weight(taxa.size());
    cutting = weight(taxa.size());
    const std::vector<char> side = best_cut(taxa, quartets);
    done_work += cutting;
    cutting = 0;
    ++cuts_done;
    const int for_right = next_node++;  // stands for the right side within the left subproblem
    const int for_left = next_node++;
    std::vector<int> left, right;
    std::vector<char> in_left(static_cast<std::size_t>(next_node), 0);
    for (std::size_t i = 0; i < taxa.size(); ++i) {
      (side[i] ? left : right).push_back(taxa[i]);
      if (side[i]) in_left[taxa[i]] = 1;
    }
    left.push_back(for_right);
    right.push_back(for_left);
    waiting += weight(left.size()) + weight(right.size());
    report();
    std::vector<Quartet> lq, rq;
    for (Quartet q : quartets) {
      const int n_left = in_left[q.a] + in_left[q.b] + in_left[q.c] + in_left[q.d];
      if (n_left == 2) continue;  // split two and two: consumed by this cut
      const bool to_left = n_left >= 3;
      for (std::int32_t* v : {&q.a, &q.b, &q.c, &q.d}) {
        if (static_cast<bool>(in_left[*v]) != to_left) *v = to_left ? for_right : for_left;
      }
      (to_left ? lq : rq).push_back(q);
    }
    quartets.clear();
    quartets.shrink_to_fit();
    std::vector<std::array<int, 2>> a = build(left, std::move(lq));
    std::vector<std::array<int, 2>> b = build(right, std::move(rq));
    // Join: the node next to each artificial leaf takes the other side's place.
    const auto neighbour = [](std::vector<std::array<int, 2>>& edges, int leaf) {
      for (std::size_t e = 0; e < edges.size(); ++e) {
        if (edges[e][0] == leaf || edges[e][1] == leaf) {
          const int other = edges[e][0] == leaf ? edges[e][1] : edges[e][0];
          edges.erase(edges.begin() + static_cast<std::ptrdiff_t>(e));
          return other;
        }
      }
      return -1;
    };
    const int u = neighbour(a, for_right);
    const int v = neighbour(b, for_left);
    a.insert(a.end(), b.begin(), b.end());
    a.push_back({u, v});
    return a;
  }
};

}  // namespace

UnrootedTree quartet_maxcut_tree(int n, std::vector<Quartet> quartets,
                                 const MaxCutOptions& options) {
  UnrootedTree tree;
  tree.leaf_count = n;
  if (n < 2) return tree;
  Builder builder;
  builder.options = options;
  builder.next_node = n;
  builder.cuts_total = std::max(n - 3, 0);
  builder.waiting = Builder::weight(static_cast<std::size_t>(n));
  // Ids: n leaves, two artificial taxa per cut (n - 3 cuts) and one centre per star: < 4n.
  builder.local.assign(static_cast<std::size_t>(4 * n + 8), 0);
  std::vector<int> taxa(n);
  std::iota(taxa.begin(), taxa.end(), 0);
  std::vector<std::array<int, 2>> edges = builder.build(taxa, std::move(quartets));
  builder.cuts_done = builder.cuts_total;
  builder.report();
  // Renumber: leaves keep 0..n-1, inner nodes get n.. in order of appearance.
  std::vector<int> id(static_cast<std::size_t>(builder.next_node), -1);
  for (int i = 0; i < n; ++i) id[i] = i;
  int next = n;
  for (auto& e : edges) {
    for (int& v : e) {
      if (id[v] < 0) id[v] = next++;
      v = id[v];
    }
  }
  tree.node_count = next;
  tree.edges = std::move(edges);
  return tree;
}

double satisfied_share(const UnrootedTree& tree, const std::vector<Quartet>& quartets) {
  const std::vector<int> dist = tree.leaf_distances();
  double total = 0, satisfied = 0;
  for (const Quartet& q : quartets) {
    total += q.w;
    if (displays_quartet(dist, tree.leaf_count, q.a, q.b, q.c, q.d)) satisfied += q.w;
  }
  return total > 0 ? satisfied / total : 1.0;
}

}  // namespace posetree
