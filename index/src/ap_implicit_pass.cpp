#include "ap_implicit_pass.h"

#include <algorithm>
#include <limits>

#include "ap_avx2_rows.h"
#include "parallel_blocks.h"

namespace posetree {
namespace {

using Entry = ApImplicitPass::Entry;

// The row loops, plain C++. The AVX2 ones below do the same IEEE operations on each element
// (no FMA), so both give the same bits; std::max(x, 0.0) is _mm256_max_pd(zero, x).
struct Plain {
  // r = alpha * s + c; a = a * keep - max(max(r, 0) - t, 0) * take; sum = a + s, over [from, to).
  static void availabilities(const float* s, double* a, const double* t, double* sum,
                             std::int64_t from, std::int64_t to, double alpha, double c,
                             double keep, double take) {
    for (std::int64_t k = from; k < to; ++k) {
      const double sk = static_cast<double>(s[k]);
      const double r = alpha * sk + c;
      const double d = (r < 0.0 ? 0.0 : r) - t[k];
      a[k] = a[k] * keep - (d < 0.0 ? 0.0 : d) * take;
      sum[k] = a[k] + sk;
    }
  }
  // p += max(alpha * s + c, 0) over [from, to).
  static void totals(const float* s, double* p, std::int64_t from, std::int64_t to, double alpha,
                     double c) {
    for (std::int64_t k = from; k < to; ++k) {
      const double r = alpha * static_cast<double>(s[k]) + c;
      p[k] += r < 0.0 ? 0.0 : r;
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
                                                             const double* t, double* sum,
                                                             std::int64_t from, std::int64_t to,
                                                             double alpha, double c, double keep,
                                                             double take) {
    const __m256d kk = _mm256_set1_pd(keep), tt = _mm256_set1_pd(take);
    const __m256d al = _mm256_set1_pd(alpha), cc = _mm256_set1_pd(c);
    const __m256d zero = _mm256_setzero_pd();
    std::int64_t k = from;
    for (; k + 4 <= to; k += 4) {
      const __m256d sk = _mm256_cvtps_pd(_mm_loadu_ps(s + k));
      const __m256d r = _mm256_add_pd(_mm256_mul_pd(al, sk), cc);
      const __m256d rp = _mm256_max_pd(zero, r);
      const __m256d drop = _mm256_max_pd(zero, _mm256_sub_pd(rp, _mm256_loadu_pd(t + k)));
      const __m256d an =
          _mm256_sub_pd(_mm256_mul_pd(_mm256_loadu_pd(a + k), kk), _mm256_mul_pd(drop, tt));
      _mm256_storeu_pd(a + k, an);
      _mm256_storeu_pd(sum + k, _mm256_add_pd(an, sk));
    }
    Plain::availabilities(s, a, t, sum, k, to, alpha, c, keep, take);
  }
  __attribute__((target("avx2"))) static void totals(const float* s, double* p, std::int64_t from,
                                                     std::int64_t to, double alpha, double c) {
    const __m256d al = _mm256_set1_pd(alpha), cc = _mm256_set1_pd(c);
    const __m256d zero = _mm256_setzero_pd();
    std::int64_t k = from;
    for (; k + 4 <= to; k += 4) {
      const __m256d r = _mm256_add_pd(_mm256_mul_pd(al, _mm256_cvtps_pd(_mm_loadu_ps(s + k))), cc);
      _mm256_storeu_pd(p + k, _mm256_add_pd(_mm256_loadu_pd(p + k), _mm256_max_pd(zero, r)));
    }
    Plain::totals(s, p, k, to, alpha, c);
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

// Calls range(from, to) over the runs of ordinary columns of row i and special(k, e, diagonal)
// at each column k that is in the list `e` (value e) or is the diagonal (e = 0 when not listed),
// in column order.
template <class Range, class Special>
void by_segments(const std::vector<Entry>& e, std::int64_t i, std::int64_t n, Range&& range,
                 Special&& special) {
  std::int64_t from = 0;
  std::size_t j = 0;
  bool diagonal_done = false;
  for (;;) {
    const std::int64_t listed = j < e.size() ? e[j].column : n;
    const std::int64_t diagonal = diagonal_done ? n : i;
    const std::int64_t k = std::min(listed, diagonal);
    if (k >= n) break;
    range(from, k);
    double value = 0;
    if (listed == k) value = e[j++].value;
    if (diagonal == k) diagonal_done = true;
    special(k, value, k == i);
    from = k + 1;
  }
  range(from, n);
}

std::int64_t block_begin(std::int64_t b, std::int64_t n) {
  return b * n / ApImplicitPass::kBlocks;
}

template <class K>
void availability_row(const float* s, double* a, const double* t, double* sum,
                      const std::vector<Entry>& e, std::int64_t i, std::int64_t n, double alpha,
                      double c, double keep, double take, char& exemplar) {
  by_segments(
      e, i, n,
      [&](std::int64_t from, std::int64_t to) {
        K::availabilities(s, a, t, sum, from, to, alpha, c, keep, take);
      },
      [&](std::int64_t k, double value, bool diagonal) {
        const double sk = static_cast<double>(s[k]);
        const double r = alpha * sk + c + value;
        if (diagonal) {
          // scikit-learn keeps -a_new: r(k,k) - total on the diagonal.
          a[k] = a[k] * keep - (r - t[k]) * take;
          exemplar = a[k] + r > 0;
        } else {
          const double d = (r < 0.0 ? 0.0 : r) - t[k];
          a[k] = a[k] * keep - (d < 0.0 ? 0.0 : d) * take;
        }
        sum[k] = a[k] + sk;
      });
}

template <class K>
void totals_row(const float* s, double* p, const std::vector<Entry>& e, std::int64_t i,
                std::int64_t n, double alpha, double c) {
  by_segments(
      e, i, n, [&](std::int64_t from, std::int64_t to) { K::totals(s, p, from, to, alpha, c); },
      [&](std::int64_t k, double value, bool diagonal) {
        const double r = alpha * static_cast<double>(s[k]) + c + value;
        p[k] += diagonal ? r : (r < 0.0 ? 0.0 : r);
      });
}

// The next responsibilities of a row from its a + s: c and e of t + 1 from those of t.
template <class K>
void next_responsibilities(const double* sum, std::int64_t n, double keep, double take, double& c,
                           std::vector<Entry>& e) {
  const double y = K::max_of(sum, n);
  const std::int64_t best = K::first_equal(sum, n, y);
  // The runner-up excludes only position `best`, so a tie for the maximum gives y2 == y.
  const double y2 = std::max(K::max_of(sum, best), K::max_of(sum + best + 1, n - best - 1));
  c = c * keep - y * take;
  for (Entry& x : e) x.value *= keep;
  const double extra = (y - y2) * take;
  if (extra == 0) return;  // a tie: r(i, best) follows the row's common formula
  const auto at = std::lower_bound(e.begin(), e.end(), best,
                                   [](const Entry& x, std::int64_t k) { return x.column < k; });
  if (at != e.end() && at->column == best) {
    at->value += extra;
  } else {
    e.insert(at, Entry{best, extra});
  }
}

}  // namespace

ApImplicitPass::ApImplicitPass(std::int64_t n, double damping, int threads)
    : n_(n),
      keep_(damping),
      take_(1 - damping),
      threads_(threads),
      c_(static_cast<std::size_t>(n), 0.0),
      e_(static_cast<std::size_t>(n)),
      totals_(static_cast<std::size_t>(n)),
      partial_(static_cast<std::size_t>(kBlocks * n)),
      sum_(static_cast<std::size_t>(kBlocks * n)) {}

void ApImplicitPass::add_totals(const float* s, std::int64_t i, double alpha, double* p) const {
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    totals_row<Avx2>(s, p, e_[i], i, n_, alpha, c_[i]);
#endif
  } else {
    totals_row<Plain>(s, p, e_[i], i, n_, alpha, c_[i]);
  }
}

void ApImplicitPass::start(const float* s) {
  const std::int64_t n = n_;
  next_alpha_ = keep_ * 0.0 + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    double* sum = sum_.data() + first * n;
    for (std::int64_t b = first; b < last; ++b) {
      double* p = partial_.data() + b * n;
      std::fill(p, p + n, 0.0);
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        const float* row = s + i * n;
        for (std::int64_t k = 0; k < n; ++k) sum[k] = 0.0 + static_cast<double>(row[k]);
        if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
          next_responsibilities<Avx2>(sum, n, keep_, take_, c_[i], e_[i]);
#endif
        } else {
          next_responsibilities<Plain>(sum, n, keep_, take_, c_[i], e_[i]);
        }
        add_totals(row, i, next_alpha_, p);
      }
    }
  });
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::row(const float* s, double* a, std::int64_t i, bool next, double* sum,
                         double* p, char& exemplar) {
  const double* t = totals_.data();
  if (use_avx2()) {
#if defined(POSETREE_AP_AVX2_ROWS)
    availability_row<Avx2>(s, a, t, sum, e_[i], i, n_, alpha_, c_[i], keep_, take_, exemplar);
    if (next) next_responsibilities<Avx2>(sum, n_, keep_, take_, c_[i], e_[i]);
#endif
  } else {
    availability_row<Plain>(s, a, t, sum, e_[i], i, n_, alpha_, c_[i], keep_, take_, exemplar);
    if (next) next_responsibilities<Plain>(sum, n_, keep_, take_, c_[i], e_[i]);
  }
  if (next) add_totals(s, i, next_alpha_, p);
}

void ApImplicitPass::iterate(const float* s, double* a, bool next, std::vector<char>& exemplar) {
  const std::int64_t n = n_;
  exemplar.resize(static_cast<std::size_t>(n));
  next_alpha_ = alpha_ * keep_ + take_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    double* sum = sum_.data() + first * n;  // this thread's row of a + s
    for (std::int64_t b = first; b < last; ++b) {
      double* p = partial_.data() + b * n;
      if (next) std::fill(p, p + n, 0.0);
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        row(s + i * n, a + i * n, i, next, sum, p, exemplar[i]);
      }
    }
  });
  if (!next) return;
  alpha_ = next_alpha_;
  combine();
}

void ApImplicitPass::responsibility_row(const float* s, std::int64_t i, double* r) const {
  const float* row = s + i * n_;
  const double c = c_[i];
  by_segments(
      e_[i], i, n_,
      [&](std::int64_t from, std::int64_t to) {
        for (std::int64_t k = from; k < to; ++k) r[k] = alpha_ * static_cast<double>(row[k]) + c;
      },
      [&](std::int64_t k, double value, bool) {
        r[k] = alpha_ * static_cast<double>(row[k]) + c + value;
      });
}

std::size_t ApImplicitPass::longest_list() const {
  std::size_t most = 0;
  for (const std::vector<Entry>& e : e_) most = std::max(most, e.size());
  return most;
}

void ApImplicitPass::combine() {
  double* total = partial_.data();  // block 0's row, then the others added in block order
  for (std::int64_t b = 1; b < kBlocks; ++b) {
    const double* p = partial_.data() + b * n_;
    for (std::int64_t k = 0; k < n_; ++k) total[k] += p[k];
  }
  std::copy(total, total + n_, totals_.begin());
}

}  // namespace posetree
