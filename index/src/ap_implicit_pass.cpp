#include "ap_implicit_pass.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ap_avx2_rows.h"
#include "parallel_blocks.h"

namespace posetree {
namespace {

using Entry = ApImplicitPass::Entry;
using Step = ApImplicitPass::Step;

// How near 0 (relative to the row's |s| and |y|) a column's closed form may come before the row
// tracks it exactly. The closed form and scikit-learn's recursion differ by a few units in the
// last place of those magnitudes per iteration at most, orders of magnitude below this.
constexpr double kMargin = 1e-8;

// The row loops, plain C++. The AVX2 ones below do the same IEEE operations on each element
// (no FMA), so both give the same bits.
struct Plain {
  // An untracked column (r < 0): a = a * keep - drop(k); sum = a + s, over [from, to).
  static void availabilities(const float* s, double* a, const double* drop, double* sum,
                             std::int64_t from, std::int64_t to, double keep) {
    for (std::int64_t k = from; k < to; ++k) {
      a[k] = a[k] * keep - drop[k];
      sum[k] = a[k] + static_cast<double>(s[k]);
    }
  }
  // The k in [from, to) whose closed form alpha * s + c is >= low, appended in order.
  static void near_zero(const float* s, std::vector<std::int64_t>& out, std::int64_t from,
                        std::int64_t to, double alpha, double c, double low) {
    for (std::int64_t k = from; k < to; ++k) {
      if (alpha * static_cast<double>(s[k]) + c >= low) out.push_back(k);
    }
  }
  static double max_of(const double* v, std::int64_t count) {
    double lane[4];
    std::fill(lane, lane + 4, -std::numeric_limits<double>::infinity());
    std::int64_t k = 0;
    for (; k + 4 <= count; k += 4) {
      for (int j = 0; j < 4; ++j) lane[j] = v[k + j] > lane[j] ? v[k + j] : lane[j];
    }
    for (; k < count; ++k) lane[0] = v[k] > lane[0] ? v[k] : lane[0];
    return std::max(std::max(lane[0], lane[1]), std::max(lane[2], lane[3]));
  }
  static std::int64_t first_equal(const double* v, std::int64_t count, double y) {
    std::int64_t k = 0;
    while (k < count && !(v[k] == y)) ++k;
    return k;
  }
};

#if defined(POSETREE_AP_AVX2_ROWS)
struct Avx2 {
  __attribute__((target("avx2"))) static void availabilities(const float* s, double* a,
                                                             const double* drop, double* sum,
                                                             std::int64_t from, std::int64_t to,
                                                             double keep) {
    const __m256d kk = _mm256_set1_pd(keep);
    std::int64_t k = from;
    for (; k + 4 <= to; k += 4) {
      const __m256d an =
          _mm256_sub_pd(_mm256_mul_pd(_mm256_loadu_pd(a + k), kk), _mm256_loadu_pd(drop + k));
      _mm256_storeu_pd(a + k, an);
      _mm256_storeu_pd(sum + k, _mm256_add_pd(an, _mm256_cvtps_pd(_mm_loadu_ps(s + k))));
    }
    Plain::availabilities(s, a, drop, sum, k, to, keep);
  }
  __attribute__((target("avx2"))) static void near_zero(const float* s,
                                                        std::vector<std::int64_t>& out,
                                                        std::int64_t from, std::int64_t to,
                                                        double alpha, double c, double low) {
    const __m256d al = _mm256_set1_pd(alpha), cc = _mm256_set1_pd(c), lo = _mm256_set1_pd(low);
    std::int64_t k = from;
    for (; k + 4 <= to; k += 4) {
      const __m256d r = _mm256_add_pd(_mm256_mul_pd(al, _mm256_cvtps_pd(_mm_loadu_ps(s + k))), cc);
      const int near = _mm256_movemask_pd(_mm256_cmp_pd(r, lo, _CMP_GE_OQ));
      for (int j = 0; j < 4; ++j) {
        if (near >> j & 1) out.push_back(k + j);
      }
    }
    Plain::near_zero(s, out, k, to, alpha, c, low);
  }
  static double max_of(const double* v, std::int64_t count) { return avx2::max_of(v, count); }
  static std::int64_t first_equal(const double* v, std::int64_t count, double y) {
    return avx2::first_equal(v, count, y);
  }
};
#endif

bool use_avx2() {
#if defined(POSETREE_AP_AVX2_ROWS)
  return avx2::available();
#else
  return false;
#endif
}

// Calls range(from, to) over the runs of untracked columns and tracked(entry) at each tracked
// column, in column order.
template <class Range, class Tracked>
void by_segments(std::vector<Entry>& list, std::int64_t n, Range&& range, Tracked&& tracked) {
  std::int64_t from = 0;
  for (Entry& x : list) {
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

template <class K>
void availability_row(const float* s, double* a, const double* t, const double* drop, double* sum,
                      std::vector<Entry>& tracked, std::int64_t i, std::int64_t n, double keep,
                      double take, char& exemplar) {
  by_segments(
      tracked, n,
      [&](std::int64_t from, std::int64_t to) {
        K::availabilities(s, a, drop, sum, from, to, keep);
      },
      [&](const Entry& x) {
        const std::int64_t k = x.column;
        const double r = x.value;
        if (k == i) {
          // scikit-learn keeps -a_new: r(k,k) - total on the diagonal.
          a[k] = a[k] * keep - (r - t[k]) * take;
          exemplar = a[k] + r > 0;
        } else {
          const double d = (r < 0.0 ? 0.0 : r) - t[k];  // std::max(std::max(r, 0), ...), to the bit
          a[k] = a[k] * keep - (d < 0.0 ? 0.0 : d) * take;
        }
        sum[k] = a[k] + static_cast<double>(s[k]);
      });
}

template <class K>
void next_row_of(const float* s, std::int64_t i, std::int64_t n, const double* sum, double keep,
                 double take, double alpha, double& c, double scale, double& y_scale,
                 std::vector<Entry>& tracked, std::vector<Step>& history,
                 std::vector<Entry>& positive, std::vector<std::int64_t>& joining) {
  const double y = K::max_of(sum, n);
  const std::int64_t best = K::first_equal(sum, n, y);
  // The runner-up excludes only position `best`, so a tie for the maximum gives y2 == y.
  const double y2 = std::max(K::max_of(sum, best), K::max_of(sum + best + 1, n - best - 1));
  history.push_back(Step{y, y2, best});
  y_scale = std::max({y_scale, std::abs(y), std::abs(y2)});
  c = c * keep - y * take;
  bool best_tracked = false;
  for (Entry& x : tracked) {
    const double m = x.column == best ? y2 : y;
    x.value = x.value * keep + (static_cast<double>(s[x.column]) - m) * take;
    best_tracked = best_tracked || x.column == best;
  }
  // The columns that join: the argmax, and those whose closed form nears 0.
  joining.clear();
  if (!best_tracked) joining.push_back(best);
  const double low = -kMargin * (scale + y_scale);
  by_segments(
      tracked, n,
      [&](std::int64_t from, std::int64_t to) {
        K::near_zero(s, joining, from, to, alpha, c, low);
      },
      [](const Entry&) {});
  if (!joining.empty()) {
    std::sort(joining.begin(), joining.end());  // the argmax may be listed twice
    joining.erase(std::unique(joining.begin(), joining.end()), joining.end());
    const std::size_t old = tracked.size();
    for (std::int64_t k : joining) {
      tracked.push_back(Entry{k, replay(history, static_cast<double>(s[k]), k, keep, take)});
    }
    const auto by_column = [](const Entry& p, const Entry& q) { return p.column < q.column; };
    std::inplace_merge(tracked.begin(), tracked.begin() + static_cast<std::ptrdiff_t>(old),
                       tracked.end(), by_column);
  }
  // The row's terms of the next column totals: max(r, 0) off the diagonal (0 where untracked),
  // r(i,i) itself.
  positive.clear();
  for (const Entry& x : tracked) {
    if (x.column == i || x.value > 0.0) positive.push_back(x);
  }
}

}  // namespace

ApImplicitPass::ApImplicitPass(std::int64_t n, double damping, int threads)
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
      sum_(static_cast<std::size_t>(kBlocks * n)),
      joining_(static_cast<std::size_t>(kBlocks)) {}

void ApImplicitPass::next_row(const float* s, std::int64_t i, const double* sum,
                              std::vector<std::int64_t>& joining) {
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    next_row_of<Avx2>(s, i, n_, sum, keep_, take_, next_alpha_, c_[i], scale_[i], y_scale_[i],
                      tracked_[i], history_[i], positive_[i], joining);
#endif
  } else {
    next_row_of<Plain>(s, i, n_, sum, keep_, take_, next_alpha_, c_[i], scale_[i], y_scale_[i],
                       tracked_[i], history_[i], positive_[i], joining);
  }
}

void ApImplicitPass::start(const float* s) {
  const std::int64_t n = n_;
  next_alpha_ = 0.0 * keep_ + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    double* sum = sum_.data() + first * n;
    for (std::int64_t b = first; b < last; ++b) {
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        const float* row = s + i * n;
        double scale = 0;
        for (std::int64_t k = 0; k < n; ++k) {
          sum[k] = 0.0 + static_cast<double>(row[k]);  // a + s with a = 0
          scale = std::max(scale, std::abs(sum[k]));
        }
        scale_[i] = scale;
        tracked_[i].assign(1, Entry{i, 0.0});  // the diagonal, always tracked; r_0 = 0
        next_row(row, i, sum, joining_[first]);
      }
    }
  });
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::row(const float* s, double* a, std::int64_t i, bool next, double* sum,
                         std::vector<std::int64_t>& joining, char& exemplar) {
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    availability_row<Avx2>(s, a, totals_.data(), drop_.data(), sum, tracked_[i], i, n_, keep_,
                           take_, exemplar);
#endif
  } else {
    availability_row<Plain>(s, a, totals_.data(), drop_.data(), sum, tracked_[i], i, n_, keep_,
                            take_, exemplar);
  }
  if (next) next_row(s, i, sum, joining);
}

void ApImplicitPass::iterate(const float* s, double* a, bool next, std::vector<char>& exemplar) {
  const std::int64_t n = n_;
  exemplar.resize(static_cast<std::size_t>(n));
  next_alpha_ = alpha_ * keep_ + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    double* sum = sum_.data() + first * n;  // this thread's row of a + s
    for (std::int64_t b = first; b < last; ++b) {
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        row(s + i * n, a + i * n, i, next, sum, joining_[first], exemplar[i]);
      }
    }
  });
  if (!next) return;
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::responsibility_row(const float* s, std::int64_t i, double* r) const {
  const float* row = s + i * n_;
  for (std::int64_t k = 0; k < n_; ++k) r[k] = alpha_ * static_cast<double>(row[k]) + c_[i];
  for (const Entry& x : tracked_[i]) r[x.column] = x.value;
}

std::size_t ApImplicitPass::longest_list() const {
  std::size_t most = 0;
  for (const std::vector<Entry>& e : tracked_) most = std::max(most, e.size());
  return most;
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
