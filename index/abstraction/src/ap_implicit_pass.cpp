#include "ap_implicit_pass.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "ap_implicit_rows.h"
#include "posetree/core/parallel_blocks.h"

namespace posetree {
namespace {

using Entry = ApImplicitPass::Entry;
using Step = ApImplicitPass::Step;
using implicit_rows::Plain;
using implicit_rows::Top2;
using implicit_rows::use_avx2;
#if defined(POSETREE_AP_AVX2_ROWS)
using implicit_rows::Avx2;
#endif

// How near 0 (relative to the row's |s| and |y|) a column's closed form may come before the row
// tracks it exactly. The closed form and scikit-learn's recursion differ by a few units in the
// last place of those magnitudes per iteration at most, orders of magnitude below this.
constexpr double kMargin = 1e-8;

// Calls range(from, to) over the runs of untracked columns and tracked(entry) at each tracked
// column, in column order.
template <class List, class Range, class Tracked>
void by_segments(List& list, std::int64_t n, Range&& range, Tracked&& tracked) {
  std::int64_t from = 0;
  for (auto& x : list) {
    range(from, x.column);
    tracked(x);
    from = x.column + 1;
  }
  range(from, n);
}

std::int64_t block_begin(std::int64_t b, std::int64_t n) {
  return b * n / ApImplicitPass::kBlocks;
}

// scikit-learn's r(i,k) after the iterations in `history`, in its operations: from r = 0,
// r = r * keep + (s - y) * take (y2 at the argmax).
double replay(const std::vector<Step>& history, double s, std::int64_t k, double keep,
              double take) {
  double r = 0;
  for (const Step& step : history) r = r * keep + (s - (step.best == k ? step.y2 : step.y)) * take;
  return r;
}

// The tracked columns' next availabilities (scikit-learn's update) and the exemplar test on the
// diagonal.
void tracked_availabilities(const double* t, std::vector<Entry>& tracked, std::int64_t i,
                            double keep, double take, char& exemplar) {
  for (Entry& x : tracked) {
    const std::int64_t k = x.column;
    const double r = x.value;
    if (k == i) {
      // scikit-learn keeps -a_new: r(k,k) - total on the diagonal.
      x.a = x.a * keep - (r - t[k]) * take;
      exemplar = x.a + r > 0;
    } else {
      const double d = (r < 0.0 ? 0.0 : r) - t[k];  // std::max(std::max(r, 0), ...), to the bit
      x.a = x.a * keep - (d < 0.0 ? 0.0 : d) * take;
    }
  }
}

// The whole row's largest two a + s (top already holds the tracked columns') and its first
// argmax: numpy's argmax over the row.
template <class K>
std::int64_t whole_row_top(const float* s, const double* g, const std::vector<Entry>& tracked,
                           std::int64_t n, double& y, double& y2, Top2& top) {
  by_segments(
      tracked, n,
      [&](std::int64_t from, std::int64_t to) { K::availabilities(s, g, from, to, top); },
      [](const Entry&) {});
  top.result(y, y2);
  std::int64_t from = 0;
  for (const Entry& x : tracked) {
    const std::int64_t k = K::first_equal(s, g, from, x.column, y);
    if (k < x.column) return k;
    if (x.a + static_cast<double>(s[x.column]) == y) return x.column;
    from = x.column + 1;
  }
  return K::first_equal(s, g, from, n, y);
}

// The untracked columns whose closed form nears 0 (s >= low), over the whole row.
template <class K>
void whole_row_near_zero(const float* s, const std::vector<Entry>& tracked, std::int64_t n,
                         float low, std::vector<std::int64_t>& out) {
  by_segments(
      tracked, n, [&](std::int64_t from, std::int64_t to) { K::near_zero(s, out, from, to, low); },
      [](const Entry&) {});
}

}  // namespace

ApImplicitPass::ApImplicitPass(std::int64_t n, double damping, int threads, std::int64_t candidates)
    : n_(n),
      keep_(damping),
      take_(1 - damping),
      threads_(threads),
      c_(static_cast<std::size_t>(n), 0.0),
      scale_(static_cast<std::size_t>(n), 0.0),
      y_scale_(static_cast<std::size_t>(n), 0.0),
      tracked_(static_cast<std::size_t>(n)),
      history_(static_cast<std::size_t>(n)),
      positive_(static_cast<std::size_t>(n)),
      totals_(static_cast<std::size_t>(n)),
      drop_(static_cast<std::size_t>(n)),
      g_(static_cast<std::size_t>(n), 0.0),
      candidates_(static_cast<std::size_t>(n)),
      beyond_(static_cast<std::size_t>(n)),
      scratch_(static_cast<std::size_t>(kBlocks)),
      first_candidates_(std::max<std::int64_t>(1, candidates)) {}

void ApImplicitPass::select_candidates(const float* s, std::int64_t i, std::int64_t count,
                                       Scratch& scratch) {
  std::vector<Candidate>& row = scratch.row;
  row.clear();
  const std::int64_t keep = std::min(count, n_ - 1);
  if (keep + 1 < n_ - 1) {
    // A threshold from every step-th similarity, ranked so that about 2 (keep + 1) columns reach
    // it; a row where fewer than keep + 1 do is selected from all its columns below.
    const std::int64_t step = std::max<std::int64_t>(1, (keep + 1) / 8);
    std::vector<float>& sample = scratch.sample;
    sample.clear();
    for (std::int64_t k = 0; k < n_; k += step) {
      if (k != i) sample.push_back(s[k]);
    }
    if (sample.empty()) sample.push_back(-std::numeric_limits<float>::infinity());
    const auto rank = static_cast<std::ptrdiff_t>(
        std::min<std::size_t>(static_cast<std::size_t>(2 * (keep + 1) / step), sample.size() - 1));
    std::nth_element(sample.begin(), sample.begin() + rank, sample.end(), std::greater<float>());
    std::vector<std::int64_t>& reach = scratch.reach;
    reach.clear();
    near_zero_of_row(s, 0, i, sample[static_cast<std::size_t>(rank)], reach);
    near_zero_of_row(s, i + 1, n_, sample[static_cast<std::size_t>(rank)], reach);
    if (static_cast<std::int64_t>(reach.size()) > keep) {
      for (std::int64_t k : reach) row.push_back(Candidate{s[k], static_cast<std::int32_t>(k)});
    }
  }
  if (row.empty()) {
    for (std::int64_t k = 0; k < n_; ++k) {
      if (k != i) row.push_back(Candidate{s[k], static_cast<std::int32_t>(k)});
    }
  }
  const auto larger = [](const Candidate& p, const Candidate& q) {
    return p.s > q.s || (p.s == q.s && p.column < q.column);
  };
  const auto kept = static_cast<std::ptrdiff_t>(keep);
  // Every column not in `row` is below all of it, so the largest left out is row[keep]'s.
  beyond_[i] = -std::numeric_limits<float>::infinity();
  if (kept < static_cast<std::ptrdiff_t>(row.size())) {
    std::nth_element(row.begin(), row.begin() + kept, row.end(), larger);
    beyond_[i] = row[static_cast<std::size_t>(kept)].s;
  }
  std::sort(row.begin(), row.begin() + kept, larger);
  candidates_[i].assign(row.begin(), row.begin() + kept);
}

void ApImplicitPass::near_zero_of_row(const float* s, std::int64_t from, std::int64_t to, float low,
                                      std::vector<std::int64_t>& out) const {
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    Avx2::near_zero(s, out, from, to, low);
#endif
  } else {
    Plain::near_zero(s, out, from, to, low);
  }
}

void ApImplicitPass::top_of_row(const float* s, std::int64_t i, Scratch& scratch, double& y,
                                double& y2, std::int64_t& best) {
  const std::vector<Entry>& tracked = tracked_[i];
  const std::vector<Candidate>& list = candidates_[i];
  const double* g = g_.data();
  const char* is_tracked = scratch.tracked.data();
  Top2 top;  // one lane, so that m2[0] is the runner-up so far
  for (const Entry& x : tracked) top.add(x.a + static_cast<double>(s[x.column]));
  const Top2 tracked_top = top;
  // g <= 0, so an untracked column's g + s <= s: once s is below the runner-up, no later
  // candidate (nor any column left out, s <= beyond) changes the two largest or the argmax.
  std::size_t reached = 0;
  while (reached < list.size() && !(static_cast<double>(list[reached].s) < top.m2[0])) {
    const Candidate c = list[reached++];
    if (!is_tracked[c.column]) top.add(g[c.column] + static_cast<double>(c.s));
  }
  if (reached < list.size() || static_cast<double>(beyond_[i]) < top.m2[0]) {
    top.result(y, y2);
    best = n_;
    for (const Entry& x : tracked) {
      if (x.a + static_cast<double>(s[x.column]) == y) {
        best = x.column;  // tracked is by column: the first is the lowest
        break;
      }
    }
    for (std::size_t j = 0; j < reached; ++j) {
      const Candidate c = list[j];
      if (c.column < best && !is_tracked[c.column] && g[c.column] + static_cast<double>(c.s) == y) {
        best = c.column;
      }
    }
    return;
  }
  // The list ran out before the runner-up: this row reads all of S, and its list doubles.
  top = tracked_top;
  ++scratch.full_rows;
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    best = whole_row_top<Avx2>(s, g, tracked, n_, y, y2, top);
#endif
  } else {
    best = whole_row_top<Plain>(s, g, tracked, n_, y, y2, top);
  }
  // Capped at n / 16 (half a byte a pair at most), past which the row goes on reading all of S.
  const auto longer = std::max<std::int64_t>(static_cast<std::int64_t>(list.size()),
                                             std::min<std::int64_t>(2 * list.size(), n_ / 16));
  if (longer > static_cast<std::int64_t>(list.size())) select_candidates(s, i, longer, scratch);
}

void ApImplicitPass::next_row(const float* s, std::int64_t i, double y, double y2,
                              std::int64_t best, Scratch& scratch) {
  std::vector<Entry>& tracked = tracked_[i];
  std::vector<Step>& history = history_[i];
  std::vector<std::int64_t>& joining = scratch.joining;
  double& c = c_[i];
  history.push_back(Step{y, y2, best});
  y_scale_[i] = std::max({y_scale_[i], std::abs(y), std::abs(y2)});
  c = c * keep_ - y * take_;
  bool best_tracked = false;
  for (Entry& x : tracked) {
    const double m = x.column == best ? y2 : y;
    x.value = x.value * keep_ + (static_cast<double>(s[x.column]) - m) * take_;
    best_tracked = best_tracked || x.column == best;
  }
  // The columns that join: the argmax, and those whose closed form nears 0.
  joining.clear();
  if (!best_tracked) joining.push_back(best);
  // alpha * s + c >= low where s >= (low - c) / alpha (alpha > 0); as a float threshold a
  // little lower (1e-6 relative, beyond float rounding), so that no such column is missed.
  const double low = -kMargin * (scale_[i] + y_scale_[i]);
  const double at = (low - c) / next_alpha_;
  const float s_low = static_cast<float>(at - std::abs(at) * 1e-6);
  if (beyond_[i] < s_low) {  // every such column is a candidate: a prefix of the list
    for (const Candidate& k : candidates_[i]) {
      if (!(k.s >= s_low)) break;
      if (!scratch.tracked[k.column]) joining.push_back(k.column);
    }
  } else if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    whole_row_near_zero<Avx2>(s, tracked, n_, s_low, joining);
#endif
  } else {
    whole_row_near_zero<Plain>(s, tracked, n_, s_low, joining);
  }
  for (const Entry& x : tracked) scratch.tracked[x.column] = 0;
  if (!joining.empty()) {
    std::sort(joining.begin(), joining.end());  // the argmax may be listed twice
    joining.erase(std::unique(joining.begin(), joining.end()), joining.end());
    const std::size_t old = tracked.size();
    for (std::int64_t k : joining) {
      // Until now its availability was the column's common one.
      tracked.push_back(
          Entry{k, replay(history, static_cast<double>(s[k]), k, keep_, take_), g_[k]});
    }
    const auto by_column = [](const Entry& p, const Entry& q) { return p.column < q.column; };
    std::inplace_merge(tracked.begin(), tracked.begin() + static_cast<std::ptrdiff_t>(old),
                       tracked.end(), by_column);
  }
  // The row's terms of the next column totals: max(r, 0) off the diagonal (0 where untracked),
  // r(i,i) itself.
  std::vector<Entry>& positive = positive_[i];
  positive.clear();
  for (const Entry& x : tracked) {
    if (x.column == i || x.value > 0.0) positive.push_back(x);
  }
}

void ApImplicitPass::start(const float* s) {
  const std::int64_t n = n_;
  next_alpha_ = 0.0 * keep_ + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    Scratch& scratch = scratch_[static_cast<std::size_t>(first)];
    scratch.tracked.assign(static_cast<std::size_t>(n), 0);
    for (std::int64_t b = first; b < last; ++b) {
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        const float* row = s + i * n;
        double scale = 0;
        for (std::int64_t k = 0; k < n; ++k) scale = std::max(scale, std::abs(double(row[k])));
        scale_[i] = scale;
        tracked_[i].assign(1, Entry{i, 0.0, 0.0});  // the diagonal, always tracked; r_0 = a_0 = 0
        select_candidates(row, i, first_candidates_, scratch);
        scratch.tracked[i] = 1;
        double y, y2;
        std::int64_t best;
        top_of_row(row, i, scratch, y, y2, best);  // a = g = 0
        next_row(row, i, y, y2, best, scratch);
      }
    }
  });
  gather_full_rows();
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::row(const float* s, std::int64_t i, bool next, Scratch& scratch,
                         char& exemplar) {
  std::vector<Entry>& tracked = tracked_[i];
  tracked_availabilities(totals_.data(), tracked, i, keep_, take_, exemplar);
  if (!next) return;
  for (const Entry& x : tracked) scratch.tracked[x.column] = 1;
  double y, y2;
  std::int64_t best;
  top_of_row(s, i, scratch, y, y2, best);
  next_row(s, i, y, y2, best, scratch);
}

void ApImplicitPass::iterate(const float* s, bool next, std::vector<char>& exemplar) {
  const std::int64_t n = n_;
  exemplar.resize(static_cast<std::size_t>(n));
  // The common availability of the columns a row does not track: scikit-learn's update with
  // max(r, 0) = 0, the same operations for every such row.
  for (std::int64_t k = 0; k < n; ++k) g_[k] = g_[k] * keep_ - drop_[k];
  next_alpha_ = alpha_ * keep_ + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    Scratch& scratch = scratch_[static_cast<std::size_t>(first)];
    scratch.tracked.resize(static_cast<std::size_t>(n), 0);
    for (std::int64_t b = first; b < last; ++b) {
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        row(s + i * n, i, next, scratch, exemplar[i]);
      }
    }
  });
  gather_full_rows();
  if (!next) return;
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::gather_full_rows() {
  for (Scratch& scratch : scratch_) {
    full_rows_ += scratch.full_rows;
    scratch.full_rows = 0;
  }
}

void ApImplicitPass::responsibility_row(const float* s, std::int64_t i, double* r) const {
  const float* row = s + i * n_;
  for (std::int64_t k = 0; k < n_; ++k) r[k] = alpha_ * static_cast<double>(row[k]) + c_[i];
  for (const Entry& x : tracked_[i]) r[x.column] = x.value;
}

void ApImplicitPass::availabilities(std::int64_t i, double* a) const {
  std::copy(g_.begin(), g_.end(), a);
  for (const Entry& x : tracked_[i]) a[x.column] = x.a;
}

std::size_t ApImplicitPass::longest_list() const {
  std::size_t most = 0;
  for (const std::vector<Entry>& e : tracked_) most = std::max(most, e.size());
  return most;
}

std::size_t ApImplicitPass::tracked_columns() const {
  std::size_t all = 0;
  for (const std::vector<Entry>& e : tracked_) all += e.size();
  return all;
}

void ApImplicitPass::combine() {
  // numpy's axis-0 sum adds the rows in order; its zero terms change nothing, so adding only the
  // listed terms, rows in order, gives its totals bit for bit.
  std::fill(totals_.begin(), totals_.end(), 0.0);
  double* t = totals_.data();
  for (const std::vector<Entry>& terms : positive_) {
    for (const Entry& x : terms) t[x.column] += x.value;
  }
  for (std::int64_t k = 0; k < n_; ++k) {
    const double d = 0.0 - t[k];
    drop_[k] = (d < 0.0 ? 0.0 : d) * take_;
  }
}

}  // namespace posetree
