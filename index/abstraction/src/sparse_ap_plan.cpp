#include "sparse_ap_plan.h"

#include <algorithm>
#include <tuple>

namespace posetree {
namespace {

// Offsets from per-rank counts.
std::vector<std::int64_t> offsets(const std::vector<std::int64_t>& counts) {
  std::vector<std::int64_t> at(counts.size() + 1, 0);
  for (std::size_t q = 0; q < counts.size(); ++q) at[q + 1] = at[q] + counts[q];
  return at;
}

}  // namespace

SparseApPlan plan_sparse_ap(const SimilarityGraph& g, int rank, int ranks) {
  SparseApPlan plan;
  const std::int64_t lo = g.first_row, rows = g.rows();
  plan.edges = static_cast<std::int64_t>(g.column.size());
  const auto local_edge = [&](std::int64_t i, std::int64_t k) {  // edge (i, k), i local
    const auto b = g.column.begin() + g.row_begin[i - lo];
    const auto e = g.column.begin() + g.row_begin[i - lo + 1];
    return static_cast<std::int64_t>(std::lower_bound(b, e, k) - g.column.begin());
  };
  // Sent r: own edges into remote columns, by (owner, column, row).
  std::vector<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>> out;
  std::vector<std::int64_t> in_count(static_cast<std::size_t>(ranks), 0);
  for (std::int64_t r = 0; r < rows; ++r) {
    for (std::int64_t e = g.row_begin[r]; e < g.row_begin[r + 1]; ++e) {
      const int q = g.shards.owner(g.column[e]);
      if (q != rank) {
        out.emplace_back(q, g.column[e], lo + r, e);
        ++in_count[q];  // symmetric: as many arrive from q, for this row as a column
      }
    }
  }
  std::sort(out.begin(), out.end());
  std::vector<std::int64_t> out_count(static_cast<std::size_t>(ranks), 0);
  for (const auto& t : out) {
    ++out_count[std::get<0>(t)];
    plan.r_out.push_back(std::get<3>(t));
  }
  plan.r_out_at = offsets(out_count);
  plan.r_in_at = offsets(in_count);
  // Received r arrive by rank, then column, then row: walk own columns in order.
  std::vector<std::int64_t> cursor(plan.r_in_at.begin(), plan.r_in_at.end() - 1);
  plan.column_source.resize(static_cast<std::size_t>(plan.edges));
  for (std::int64_t r = 0; r < rows; ++r) {
    for (std::int64_t e = g.row_begin[r]; e < g.row_begin[r + 1]; ++e) {
      const std::int64_t i = g.column[e];
      const int q = g.shards.owner(i);
      plan.column_source[e] = q == rank ? local_edge(i, lo + r) : plan.edges + cursor[q]++;
    }
  }
  // Totals: own column k goes to every other rank with a row next to it (k's neighbours), once.
  std::vector<std::int64_t> total_count(static_cast<std::size_t>(ranks), 0);
  std::vector<std::vector<std::int64_t>> total_to(static_cast<std::size_t>(ranks));
  for (std::int64_t r = 0; r < rows; ++r) {
    int last = -1;  // neighbours are sorted, so one owner's rows are consecutive
    for (std::int64_t e = g.row_begin[r]; e < g.row_begin[r + 1]; ++e) {
      const int q = g.shards.owner(g.column[e]);
      if (q != rank && q != last) total_to[q].push_back(r);
      last = q;
    }
  }
  for (int q = 0; q < ranks; ++q) {
    total_count[q] = static_cast<std::int64_t>(total_to[q].size());
    plan.total_out.insert(plan.total_out.end(), total_to[q].begin(), total_to[q].end());
  }
  plan.total_out_at = offsets(total_count);
  // What arrives from q: the distinct columns of q that own edges touch, ascending.
  std::vector<std::vector<std::int64_t>> from(static_cast<std::size_t>(ranks));
  for (const auto& t : out) from[std::get<0>(t)].push_back(std::get<1>(t));
  std::vector<std::int64_t> in_totals(static_cast<std::size_t>(ranks), 0);
  for (int q = 0; q < ranks; ++q) {
    from[q].erase(std::unique(from[q].begin(), from[q].end()), from[q].end());
    in_totals[q] = static_cast<std::int64_t>(from[q].size());
  }
  plan.total_in_at = offsets(in_totals);
  plan.edge_total.resize(static_cast<std::size_t>(plan.edges));
  for (std::int64_t e = 0; e < plan.edges; ++e) {
    const std::int64_t k = g.column[e];
    const int q = g.shards.owner(k);
    plan.edge_total[e] =
        q == rank ? k - lo
                  : rows + plan.total_in_at[q] +
                        (std::lower_bound(from[q].begin(), from[q].end(), k) - from[q].begin());
  }
  return plan;
}

}  // namespace posetree
