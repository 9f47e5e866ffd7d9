#include "posetree/abstraction/sparse_affinity_propagation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "ap_convergence.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/crc32.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"
#include "sparse_ap_checkpoint.h"
#include "sparse_ap_labels.h"
#include "sparse_ap_plan.h"

namespace posetree {
namespace {

// This rank's messages: its rows' edges and diagonal; r also has room for the responsibilities
// other ranks send for its columns, and totals for the column totals they send back.
struct SparseState {
  const SimilarityGraph* g = nullptr;
  SparseApPlan plan;
  std::vector<double> s, r, a;  // per edge (r: then the received ones)
  std::vector<double> s_self, r_self, a_self;
  std::vector<double> totals;              // own columns', then received ones
  std::vector<double> r_send, total_send;  // packed for the exchange
};

// Row i (local r): r(i,k) from the largest and second largest a + s over i's edges and itself.
void update_row(SparseState& st, std::int64_t row, double keep, double take) {
  const SimilarityGraph& g = *st.g;
  const std::int64_t i = g.first_row + row;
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
  const std::int64_t begin = g.row_begin[row], end = g.row_begin[row + 1];
  std::int64_t e = begin;
  for (; e < end && g.column[e] < i; ++e) visit(st.a[e] + st.s[e], e);
  visit(st.a_self[row] + st.s_self[row], -1);
  for (; e < end; ++e) visit(st.a[e] + st.s[e], e);
  for (e = begin; e < end; ++e) {
    st.r[e] = st.r[e] * keep + (st.s[e] - (e == best ? y2 : y)) * take;
  }
  st.r_self[row] = st.r_self[row] * keep + (st.s_self[row] - (best == -1 ? y2 : y)) * take;
}

// Column k (local): the total r(k,k) + sum of the other positive r(i,k), added in row order
// (wherever those r were computed), and a(k,k) = total - r(k,k), damped.
void update_column_total(SparseState& st, std::int64_t col, double keep, double take) {
  const SimilarityGraph& g = *st.g;
  const std::int64_t k = g.first_row + col;
  double total = 0;
  bool self_added = false;
  for (std::int64_t e = g.row_begin[col]; e < g.row_begin[col + 1]; ++e) {
    if (!self_added && g.column[e] > k) {
      total += st.r_self[col];
      self_added = true;
    }
    total += std::max(st.r[st.plan.column_source[e]], 0.0);
  }
  if (!self_added) total += st.r_self[col];
  st.totals[col] = total;
  st.a_self[col] = st.a_self[col] * keep - (st.r_self[col] - total) * take;
}

// One iteration on this rank: rows, responsibilities out, totals, totals back, availabilities.
void iterate(SparseState& st, double keep, double take, int threads, RankExchange& ex) {
  const std::int64_t rows = st.g->rows(), edges = st.plan.edges;
  parallel_blocks(rows, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t i = b; i < e; ++i) update_row(st, i, keep, take);
  });
  for (std::size_t q = 0; q < st.plan.r_out.size(); ++q) st.r_send[q] = st.r[st.plan.r_out[q]];
  ex.all_to_all(st.r_send.data(), st.plan.r_out_at, st.r.data() + edges, st.plan.r_in_at,
                sizeof(double));
  parallel_blocks(rows, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t k = b; k < e; ++k) update_column_total(st, k, keep, take);
  });
  for (std::size_t q = 0; q < st.plan.total_out.size(); ++q)
    st.total_send[q] = st.totals[st.plan.total_out[q]];
  ex.all_to_all(st.total_send.data(), st.plan.total_out_at, st.totals.data() + rows,
                st.plan.total_in_at, sizeof(double));
  parallel_blocks(edges, threads, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t in = b; in < e; ++in) {
      const double total = st.totals[st.plan.edge_total[in]];
      st.a[in] = st.a[in] * keep - std::max(std::max(st.r[in], 0.0) - total, 0.0) * take;
    }
  });
}

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finalizer
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Tie-breaking noise as scikit-learn's in size, (eps s + 100 tiny) N(0, 1), but N(0, 1) drawn
// from a hash of (seed, i, j) by Box-Muller: a function of the global edge, not of a stream, so
// any split over ranks (or threads) adds the same noise to each similarity.
double with_noise(double s, std::uint32_t seed, std::int64_t i, std::int64_t j) {
  const std::uint64_t h =
      mix(mix(mix(seed) ^ static_cast<std::uint64_t>(i)) ^ static_cast<std::uint64_t>(j));
  const std::uint64_t h2 = mix(h);
  const double u1 = (static_cast<double>(h >> 11) + 1) * 0x1p-53;  // (0, 1]
  const double u2 = static_cast<double>(h2 >> 11) * 0x1p-53;
  const double normal = std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  return s +
         (std::numeric_limits<double>::epsilon() * s + std::numeric_limits<double>::min() * 100) *
             normal;
}

void add_noise(SparseState& st, std::uint32_t seed, int threads) {
  const SimilarityGraph& g = *st.g;
  parallel_blocks(g.rows(), threads, [&](std::int64_t b, std::int64_t end) {
    for (std::int64_t row = b; row < end; ++row) {
      const std::int64_t i = g.first_row + row;
      for (std::int64_t e = g.row_begin[row]; e < g.row_begin[row + 1]; ++e)
        st.s[e] = with_noise(st.s[e], seed, i, g.column[e]);
      st.s_self[row] = with_noise(st.s_self[row], seed, i, i);
    }
  });
}

// What a checkpoint must match: this rank's shard of the graph and every parameter that
// changes the messages.
std::uint32_t fingerprint(const SimilarityGraph& g, const ApOptions& o, int ranks) {
  std::uint32_t c = crc32(g.column.data(), g.column.size() * sizeof(std::int64_t));
  c = crc32(g.similarity.data(), g.similarity.size() * sizeof(float), c);
  const double numbers[] = {*o.preference,
                            o.damping,
                            static_cast<double>(o.sklearn_noise),
                            static_cast<double>(o.noise_seed),
                            static_cast<double>(ranks),
                            static_cast<double>(g.first_row),
                            static_cast<double>(g.n)};
  return crc32(numbers, sizeof numbers, c);
}

// Per rank, one count of this rank's.
std::vector<std::int64_t> per_rank(RankExchange& ex, std::int64_t mine) {
  return gather_all(ex, std::vector<std::int64_t>{mine});
}

}  // namespace

Result<ApResult> sparse_affinity_propagation(const float* poses, const SimilarityGraph& graph,
                                             const ApOptions& options) {
  if (Status ok = validate_ap_options(options); !ok) return ok.error();
  if (!options.preference)
    return Error{"sparse AP: preference must be given (see abstract_poses_sparse)"};
  LocalExchange one;
  RankExchange& ex = options.exchange ? *options.exchange : one;
  const std::int64_t n = graph.n, rows = graph.rows();
  const double preference = *options.preference;
  ApResult out;
  out.preference = preference;
  SparseState st;
  st.g = &graph;
  st.plan = plan_sparse_ap(graph, ex.rank(), ex.ranks());
  const std::int64_t edges = st.plan.edges, ranks = ex.ranks();
  st.s.assign(graph.similarity.begin(), graph.similarity.end());
  st.r.assign(static_cast<std::size_t>(edges + st.plan.r_in_at[ranks]), 0.0);
  st.a.assign(st.s.size(), 0.0);
  st.s_self.assign(static_cast<std::size_t>(rows), preference);
  st.r_self.assign(static_cast<std::size_t>(rows), 0.0);
  st.a_self.assign(static_cast<std::size_t>(rows), 0.0);
  st.totals.assign(static_cast<std::size_t>(rows + st.plan.total_in_at[ranks]), 0.0);
  st.r_send.resize(st.plan.r_out.size());
  st.total_send.resize(st.plan.total_out.size());
  if (options.sklearn_noise) add_noise(st, options.noise_seed, options.threads);
  out.shards.ranks = ex.ranks();
  out.shards.rows = per_rank(ex, rows);
  out.shards.edges = per_rank(ex, edges);
  out.shards.r_sent = per_rank(ex, static_cast<std::int64_t>(st.plan.r_out.size()));
  out.shards.totals_sent = per_rank(ex, static_cast<std::int64_t>(st.plan.total_out.size()));
  std::int64_t pairs = graph.pairs_sent;
  ex.sum(&pairs, 1);
  out.shards.graph_pairs_sent = pairs;
  const double keep = options.damping, take = 1 - options.damping;
  ApConvergence convergence(rows, options, graph.first_row, &ex);
  const std::uint32_t print = fingerprint(graph, options, ex.ranks());
  int start = 0;
  if (!options.checkpoint_dir.empty()) {
    std::string why;
    if (std::optional<ApCheckpoint> c =
            read_ap_checkpoint(options.checkpoint_dir, print, edges, rows, ex, &why)) {
      std::copy(c->r.begin(), c->r.end(), st.r.begin());
      st.a = std::move(c->a);
      st.r_self = std::move(c->r_self);
      st.a_self = std::move(c->a_self);
      convergence.restore(std::move(c->exemplar), c->unchanged);
      start = out.shards.resumed_from = c->iterations;
      if (options.stage)
        options.stage("resumed from the checkpoint after iteration " + std::to_string(start));
    } else if (options.stage) {
      options.stage("no checkpoint to resume (" + why + ")");
    }
  }
  for (int it = start; it < options.max_iter; ++it) {
    iterate(st, keep, take, options.threads, ex);
    const auto exemplar = [&](std::int64_t k) { return st.a_self[k] + st.r_self[k] > 0; };
    if (convergence.record(it, exemplar, out)) break;
    if (!options.checkpoint_dir.empty() && (it + 1) % options.checkpoint_every == 0) {
      ApCheckpoint c;
      c.iterations = it + 1;
      c.unchanged = convergence.unchanged();
      c.r.assign(st.r.begin(), st.r.begin() + edges);
      c.a = st.a;
      c.r_self = st.r_self;
      c.a_self = st.a_self;
      c.exemplar = convergence.flags();
      if (Status ok = write_ap_checkpoint(options.checkpoint_dir, print, c, ex); !ok)
        return ok.error();
    }
  }
  const std::vector<std::int64_t> candidates = gather_all(ex, convergence.candidates());
  if (candidates.empty()) {
    out.labels.assign(static_cast<std::size_t>(n), -1);
    return out;
  }
  out.labels =
      sparse_ap_labels(poses, n, candidates, preference, options.threads, graph.shards, ex);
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
  LocalExchange one;
  RankExchange& ex = o.exchange ? *o.exchange : one;
  const SimilarityGraph graph = knn_similarity_graph_shard(
      poses, n, k, o.threads, row_shards(n, ex.ranks(), o.clip_starts), ex, o.graph_progress);
  if (o.stage) {
    o.stage("neighbour graph: " + std::to_string(graph.column.size()) + " edges" +
            (ex.ranks() > 1 ? " on this rank" : "") + " after " + std::to_string(seconds()) + " s");
  }
  return sparse_affinity_propagation(poses, graph, o);
}

}  // namespace posetree
