#include "posetree/abstraction/sparse_affinity_propagation.h"

#include <algorithm>
#include <chrono>
#include <limits>

#include "ap_convergence.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/pose_vp_tree.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"
#include "sklearn_noise.h"

namespace posetree {
namespace {

// Messages on the graph's edges, plus the diagonal (self-similarity = preference) per point.
struct SparseState {
  const SimilarityGraph* g = nullptr;
  std::vector<std::int64_t> mirror;  // edge (i, j) -> edge (j, i)
  std::vector<double> s, r, a;       // per edge
  std::vector<double> s_self, r_self, a_self;
};

std::vector<std::int64_t> mirror_edges(const SimilarityGraph& g) {
  std::vector<std::int64_t> mirror(g.column.size());
  for (std::int64_t i = 0; i < g.n; ++i) {
    for (std::int64_t e = g.row_begin[i]; e < g.row_begin[i + 1]; ++e) {
      const std::int64_t j = g.column[e];
      const auto begin = g.column.begin() + g.row_begin[j];
      const auto end = g.column.begin() + g.row_begin[j + 1];
      mirror[e] = std::lower_bound(begin, end, i) - g.column.begin();
    }
  }
  return mirror;
}

// Row i: r(i,k) from the largest and second largest a + s over i's edges and itself.
void update_row(SparseState& st, std::int64_t i, double keep, double take) {
  const SimilarityGraph& g = *st.g;
  double y = -std::numeric_limits<double>::infinity(), y2 = y;
  std::int64_t best = 0;  // an edge, or -1 for the diagonal
  // Visited in column order with the diagonal in its place, so ties go first-come as numpy's.
  const auto visit = [&](double v, std::int64_t id) {
    if (v > y) {
      y2 = y;
      y = v;
      best = id;
    } else if (v > y2) {
      y2 = v;
    }
  };
  const std::int64_t begin = g.row_begin[i], end = g.row_begin[i + 1];
  std::int64_t e = begin;
  for (; e < end && g.column[e] < i; ++e) visit(st.a[e] + st.s[e], e);
  visit(st.a_self[i] + st.s_self[i], -1);
  for (; e < end; ++e) visit(st.a[e] + st.s[e], e);
  for (e = begin; e < end; ++e) {
    st.r[e] = st.r[e] * keep + (st.s[e] - (e == best ? y2 : y)) * take;
  }
  st.r_self[i] = st.r_self[i] * keep + (st.s_self[i] - (best == -1 ? y2 : y)) * take;
}

// Column k: a(i,k) = min(0, r(k,k) + sum of the other positive r(i',k)); a(k,k) without the min.
void update_column(SparseState& st, std::int64_t k, double keep, double take) {
  const SimilarityGraph& g = *st.g;
  double total = 0;
  bool self_added = false;
  for (std::int64_t e = g.row_begin[k]; e < g.row_begin[k + 1]; ++e) {
    if (!self_added && g.column[e] > k) {
      total += st.r_self[k];
      self_added = true;
    }
    total += std::max(st.r[st.mirror[e]], 0.0);
  }
  if (!self_added) total += st.r_self[k];
  for (std::int64_t e = g.row_begin[k]; e < g.row_begin[k + 1]; ++e) {
    const std::int64_t in = st.mirror[e];  // edge (i, k)
    st.a[in] = st.a[in] * keep - std::max(std::max(st.r[in], 0.0) - total, 0.0) * take;
  }
  st.a_self[k] = st.a_self[k] * keep - (st.r_self[k] - total) * take;
}

// The index into `ex` of the exemplar most similar to pose i (first on ties).
std::size_t nearest(const float* poses, std::int64_t i, const std::vector<std::int64_t>& ex,
                    double preference) {
  std::size_t best = 0;
  double best_s = -std::numeric_limits<double>::infinity();
  for (std::size_t q = 0; q < ex.size(); ++q) {
    const double s = ex[q] == i
                         ? preference
                         : pose_similarity(poses + i * kPoseFloats, poses + ex[q] * kPoseFloats);
    if (s > best_s) {
      best_s = s;
      best = q;
    }
  }
  return best;
}

// Per point, the index into `ex` of its most similar exemplar (first on ties); exemplars map to
// themselves. Beyond 64 exemplars through a vantage-point tree over them, which finds
// the same one: it orders by (distance, position in ex).
std::vector<std::int64_t> assign(const float* poses, std::int64_t n,
                                 const std::vector<std::int64_t>& ex, double preference,
                                 int threads) {
  std::vector<std::int64_t> c(static_cast<std::size_t>(n));
  if (ex.size() > 64) {
    std::vector<float> ex_poses;
    ex_poses.reserve(ex.size() * kPoseFloats);
    for (std::int64_t e : ex) {
      ex_poses.insert(ex_poses.end(), poses + e * kPoseFloats, poses + (e + 1) * kPoseFloats);
    }
    const PoseVpTree tree(ex_poses.data(), static_cast<std::int64_t>(ex.size()));
    parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        c[i] = tree.nearest(poses + i * kPoseFloats, 1).front().second;
      }
    });
  } else {
    parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        c[i] = static_cast<std::int64_t>(nearest(poses, i, ex, preference));
      }
    });
  }
  for (std::size_t q = 0; q < ex.size(); ++q) c[ex[q]] = static_cast<std::int64_t>(q);
  return c;
}

// scikit-learn's refinement with exact similarities: each cluster's exemplar becomes the member
// with the largest summed similarity to the cluster (self counts as the preference).
std::vector<std::int64_t> labels_of(const float* poses, std::int64_t n,
                                    std::vector<std::int64_t> ex, double preference, int threads) {
  const std::vector<std::int64_t> first = assign(poses, n, ex, preference, threads);
  std::vector<std::vector<std::int64_t>> members(ex.size());
  for (std::int64_t i = 0; i < n; ++i) members[first[i]].push_back(i);
  parallel_blocks(
      static_cast<std::int64_t>(ex.size()), threads, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t q = b; q < e; ++q) {
          const std::vector<std::int64_t>& ii = members[q];
          double best_sum = -std::numeric_limits<double>::infinity();
          for (std::int64_t j : ii) {
            double sum = 0;
            for (std::int64_t row : ii) {
              sum += row == j ? preference
                              : pose_similarity(poses + row * kPoseFloats, poses + j * kPoseFloats);
            }
            if (sum > best_sum) {
              best_sum = sum;
              ex[q] = j;
            }
          }
        }
      });
  const std::vector<std::int64_t> second = assign(poses, n, ex, preference, threads);
  std::vector<std::int64_t> labels(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) labels[i] = ex[second[i]];
  return labels;
}

// Tie-breaking noise as scikit-learn's, in double, over the edges row by row, then the diagonal.
// One stream of draws over the edges, then the self-similarities: drawn as one array.
void add_noise(SparseState& st, std::uint32_t seed, int threads) {
  std::vector<double> all(st.s);
  all.insert(all.end(), st.s_self.begin(), st.s_self.end());
  add_sklearn_noise(all.data(), static_cast<std::int64_t>(all.size()), seed, threads);
  const auto edges = static_cast<std::ptrdiff_t>(st.s.size());
  std::copy(all.begin(), all.begin() + edges, st.s.begin());
  std::copy(all.begin() + edges, all.end(), st.s_self.begin());
}

}  // namespace

Result<ApResult> sparse_affinity_propagation(const float* poses, const SimilarityGraph& graph,
                                             const ApOptions& options) {
  if (Status ok = validate_ap_options(options); !ok) return ok.error();
  if (!options.preference)
    return Error{"sparse AP: preference must be given (see abstract_poses_sparse)"};
  const std::int64_t n = graph.n;
  const double preference = *options.preference;
  ApResult out;
  out.preference = preference;
  SparseState st;
  st.g = &graph;
  st.mirror = mirror_edges(graph);
  st.s.assign(graph.similarity.begin(), graph.similarity.end());
  st.r.assign(st.s.size(), 0.0);
  st.a.assign(st.s.size(), 0.0);
  st.s_self.assign(static_cast<std::size_t>(n), preference);
  st.r_self.assign(static_cast<std::size_t>(n), 0.0);
  st.a_self.assign(static_cast<std::size_t>(n), 0.0);
  if (options.sklearn_noise) add_noise(st, options.noise_seed, options.threads);
  const double keep = options.damping, take = 1 - options.damping;
  ApConvergence convergence(n, options);
  for (int it = 0; it < options.max_iter; ++it) {
    parallel_blocks(n, options.threads, [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t i = b; i < e; ++i) update_row(st, i, keep, take);
    });
    parallel_blocks(n, options.threads, [&](std::int64_t b, std::int64_t e) {
      for (std::int64_t k = b; k < e; ++k) update_column(st, k, keep, take);
    });
    const auto exemplar = [&](std::int64_t k) { return st.a_self[k] + st.r_self[k] > 0; };
    if (convergence.record(it, exemplar, out)) break;
  }
  const std::vector<std::int64_t> candidates = convergence.candidates();
  if (candidates.empty()) {
    out.labels.assign(static_cast<std::size_t>(n), -1);
    return out;
  }
  out.labels = labels_of(poses, n, candidates, preference, options.threads);
  out.exemplars = out.labels;
  std::sort(out.exemplars.begin(), out.exemplars.end());
  out.exemplars.erase(std::unique(out.exemplars.begin(), out.exemplars.end()), out.exemplars.end());
  return out;
}

Result<ApResult> abstract_poses_sparse(const float* poses, std::int64_t n, int k,
                                       const ApOptions& options, const std::string& source,
                                       MedianEstimate* median) {
  if (Status ok = validate_ap_options(options); !ok) return ok.error();
  if (k < 1) return Error{"sparse: k must be at least 1, got " + std::to_string(k)};
  if (Status ok = check_poses(poses, n, source); !ok) return ok.error();
  ApOptions o = options;
  const auto started = std::chrono::steady_clock::now();
  const auto seconds = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  };
  if (!o.preference) {
    const MedianEstimate m = median_similarity(poses, n, o.threads);
    if (median) *median = m;
    o.preference = o.delta * m.median;
    if (o.stage) {
      o.stage("median similarity " + std::to_string(m.median) + " (" +
              (m.exact ? "exact, all " : "sampled, ") + std::to_string(m.pairs) + " pairs) after " +
              std::to_string(seconds()) + " s");
    }
  }
  if (n == 1) {
    ApResult single;
    single.labels = single.exemplars = {0};
    single.converged = true;
    single.preference = *o.preference;
    return single;
  }
  const SimilarityGraph graph = knn_similarity_graph(poses, n, k, o.threads, o.graph_progress);
  if (o.stage) {
    o.stage("neighbour graph: " + std::to_string(graph.column.size()) + " edges after " +
            std::to_string(seconds()) + " s");
  }
  return sparse_affinity_propagation(poses, graph, o);
}

}  // namespace posetree
