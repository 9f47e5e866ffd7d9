#include "ap_kernels.h"

#include <algorithm>
#include <limits>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "ap_avx2_rows.h"
#include "posetree/core/parallel_blocks.h"

namespace posetree {
namespace {

// The row loops below come three times: plain C++ for any types, SSE2 for double messages (two
// lanes; every x86-64 has it) and, for float similarities with double messages on a CPU with
// AVX2, ap_avx2_rows.h (four lanes). Both do the same IEEE operations on each element in the same
// order, so they round alike; std::max(x, c) is (x < c ? c : x), which is _mm_max_pd(c, x) to the
// bit (NaN and signed zeros included). Without SSE2 the plain loops run.
#if defined(__SSE2__)
inline __m128d load2(const double* p) {
  return _mm_loadu_pd(p);
}
inline __m128d load2(const float* p) {
  return _mm_cvtps_pd(_mm_castpd_ps(_mm_load_sd(reinterpret_cast<const double*>(p))));
}
#endif

// numpy's argmax: the first index of the largest value.
template <class T>
std::int64_t first_argmax(const T* v, std::int64_t count) {
  std::int64_t best = 0;
  for (std::int64_t k = 1; k < count; ++k) {
    if (v[k] > v[best]) best = k;
  }
  return best;
}

// The largest of v[0, count), -inf when empty; four lanes, since max is exact in any order.
template <class T>
T max_of(const T* v, std::int64_t count) {
  T lane[4];
  std::fill(lane, lane + 4, -std::numeric_limits<T>::infinity());
  std::int64_t k = 0;
  for (; k + 4 <= count; k += 4) {
    for (int j = 0; j < 4; ++j) lane[j] = v[k + j] > lane[j] ? v[k + j] : lane[j];
  }
  for (; k < count; ++k) lane[0] = v[k] > lane[0] ? v[k] : lane[0];
  return std::max(std::max(lane[0], lane[1]), std::max(lane[2], lane[3]));
}

#if defined(__SSE2__)
template <>
double max_of(const double* v, std::int64_t count) {
#if defined(POSETREE_AP_AVX2_ROWS)
  if (avx2::available()) return avx2::max_of(v, count);
#endif
  const __m128d low = _mm_set1_pd(-std::numeric_limits<double>::infinity());
  __m128d lane[4] = {low, low, low, low};
  std::int64_t k = 0;
  for (; k + 8 <= count; k += 8) {
    for (int j = 0; j < 4; ++j) lane[j] = _mm_max_pd(_mm_loadu_pd(v + k + 2 * j), lane[j]);
  }
  double out[8];
  for (int j = 0; j < 4; ++j) _mm_storeu_pd(out + 2 * j, lane[j]);
  double best = -std::numeric_limits<double>::infinity();
  for (double x : out) best = x > best ? x : best;
  for (; k < count; ++k) best = v[k] > best ? v[k] : best;
  return best;
}
#endif

// The first k with v[k] == y (count when none).
template <class T>
std::int64_t first_equal(const T* v, std::int64_t count, T y) {
  std::int64_t k = 0;
#if defined(POSETREE_AP_AVX2_ROWS)
  if constexpr (std::is_same_v<T, double>) {
    if (avx2::available()) return avx2::first_equal(v, count, y);
  }
#endif
#if defined(__SSE2__)
  if constexpr (std::is_same_v<T, double>) {
    const __m128d want = _mm_set1_pd(y);
    for (; k + 4 <= count; k += 4) {
      const __m128d e0 = _mm_cmpeq_pd(_mm_loadu_pd(v + k), want);
      const __m128d e1 = _mm_cmpeq_pd(_mm_loadu_pd(v + k + 2), want);
      if (_mm_movemask_pd(_mm_or_pd(e0, e1)) != 0) break;
    }
  }
#endif
  for (; k < count; ++k) {
    if (v[k] == y) return k;
  }
  return count;
}

// Index into `exemplars` of the one most similar to point i (first on ties, as numpy).
template <class S, class M>
std::int64_t nearest(const ApMatrices<S, M>& m, std::int64_t i,
                     const std::vector<std::int64_t>& exemplars) {
  const S* row = m.s.data() + i * m.n;
  std::size_t best = 0;
  for (std::size_t k = 1; k < exemplars.size(); ++k) {
    if (row[exemplars[k]] > row[exemplars[best]]) best = k;
  }
  return static_cast<std::int64_t>(best);
}

template <class S, class M>
std::vector<std::int64_t> assign(const ApMatrices<S, M>& m,
                                 const std::vector<std::int64_t>& exemplars, int threads) {
  std::vector<std::int64_t> c(static_cast<std::size_t>(m.n));
  parallel_blocks(m.n, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) c[i] = nearest(m, i, exemplars);
  });
  for (std::size_t k = 0; k < exemplars.size(); ++k) c[exemplars[k]] = static_cast<std::int64_t>(k);
  return c;
}

// One row of r <- damping * r + (1 - damping) * (s - max over other k' of (a + s)). When
// `with_sum` is false, sum[0, n) already holds a + s.
template <class S, class M>
void responsibility_row(const S* s, const M* a, M* r, std::int64_t n, double damping,
                        std::vector<M>& sum, bool with_sum = true) {
  const M keep = static_cast<M>(damping);
  const M take = static_cast<M>(1 - damping);
  M* v = sum.data();
  std::int64_t k = 0;
#if defined(POSETREE_AP_AVX2_ROWS)
  constexpr bool kAvx2Types = std::is_same_v<S, float> && std::is_same_v<M, double>;
  const bool avx2 = kAvx2Types && avx2::available();
  if constexpr (kAvx2Types) {
    if (avx2 && with_sum) avx2::add_row(a, s, v, n);
    if (avx2) k = n;
  }
#endif
  if (with_sum) {
#if defined(__SSE2__)
    if constexpr (std::is_same_v<M, double>) {
      for (; k + 2 <= n; k += 2) {
        _mm_storeu_pd(v + k, _mm_add_pd(_mm_loadu_pd(a + k), load2(s + k)));
      }
    }
#endif
    for (; k < n; ++k) v[k] = a[k] + static_cast<M>(s[k]);
  }
  const M y = max_of(v, n);
  const std::int64_t best = first_equal(v, n, y);
  // The runner-up excludes only position `best`, so a tie for the maximum gives y2 == y.
  const M y2 = std::max(max_of(v, best), max_of(v + best + 1, n - best - 1));
  const M r_best = r[best];
  k = 0;
#if defined(POSETREE_AP_AVX2_ROWS)
  if constexpr (kAvx2Types) {
    if (avx2) avx2::damp_row(s, r, n, keep, take, y);
    if (avx2) k = n;
  }
#endif
#if defined(__SSE2__)
  if constexpr (std::is_same_v<M, double>) {
    const __m128d kk = _mm_set1_pd(keep), tt = _mm_set1_pd(take), yy = _mm_set1_pd(y);
    for (; k + 2 <= n; k += 2) {
      const __m128d keep_r = _mm_mul_pd(_mm_loadu_pd(r + k), kk);
      _mm_storeu_pd(r + k, _mm_add_pd(keep_r, _mm_mul_pd(_mm_sub_pd(load2(s + k), yy), tt)));
    }
  }
#endif
  for (; k < n; ++k) r[k] = r[k] * keep + (static_cast<M>(s[k]) - y) * take;
  r[best] = r_best * keep + (static_cast<M>(s[best]) - y2) * take;
}

// The availability update of one row from the column totals t (the diagonal is the caller's),
// writing a + s into sum for the responsibilities that follow.
template <class S, class M>
void availability_row(const S* s, M* a, const M* r, const M* t, std::int64_t n, M keep, M take,
                      M* sum) {
  std::int64_t k = 0;
#if defined(POSETREE_AP_AVX2_ROWS)
  if constexpr (std::is_same_v<S, float> && std::is_same_v<M, double>) {
    if (avx2::available()) return avx2::availability_row(s, a, r, t, n, keep, take, sum);
  }
#endif
#if defined(__SSE2__)
  if constexpr (std::is_same_v<M, double>) {
    const __m128d kk = _mm_set1_pd(keep), tt = _mm_set1_pd(take), zero = _mm_setzero_pd();
    for (; k + 2 <= n; k += 2) {
      const __m128d rp = _mm_max_pd(zero, _mm_loadu_pd(r + k));
      const __m128d drop = _mm_max_pd(zero, _mm_sub_pd(rp, _mm_loadu_pd(t + k)));
      const __m128d an = _mm_sub_pd(_mm_mul_pd(_mm_loadu_pd(a + k), kk), _mm_mul_pd(drop, tt));
      _mm_storeu_pd(a + k, an);
      _mm_storeu_pd(sum + k, _mm_add_pd(an, load2(s + k)));
    }
  }
#endif
  for (; k < n; ++k) {
    a[k] = a[k] * keep - std::max(std::max(r[k], M(0)) - t[k], M(0)) * take;
    sum[k] = a[k] + static_cast<M>(s[k]);
  }
}

// t += max(r, 0) over [begin, end) of one row.
template <class M>
void add_positive(const M* r, M* t, std::int64_t begin, std::int64_t end) {
  std::int64_t k = begin;
#if defined(POSETREE_AP_AVX2_ROWS)
  if constexpr (std::is_same_v<M, double>) {
    if (avx2::available()) avx2::add_positive(r, t, begin, end);
    if (avx2::available()) k = end;
  }
#endif
#if defined(__SSE2__)
  if constexpr (std::is_same_v<M, double>) {
    const __m128d zero = _mm_setzero_pd();
    for (; k + 2 <= end; k += 2) {
      _mm_storeu_pd(t + k, _mm_add_pd(_mm_loadu_pd(t + k), _mm_max_pd(zero, _mm_loadu_pd(r + k))));
    }
  }
#endif
  for (; k < end; ++k) t[k] += std::max(r[k], M(0));
}

}  // namespace

template <class S, class M>
void update_responsibilities(ApMatrices<S, M>& m, double damping, int threads) {
  const std::int64_t n = m.n;
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<M> sum(static_cast<std::size_t>(n));
    for (std::int64_t i = begin; i < end; ++i) {
      responsibility_row(m.s.data() + i * n, m.a.data() + i * n, m.r.data() + i * n, n, damping,
                         sum);
    }
  });
}

template <class S, class M>
void column_totals(const ApMatrices<S, M>& m, std::vector<M>& total, std::int64_t first_row,
                   int threads) {
  const std::int64_t n = m.n;
  if (first_row == 0) total.assign(static_cast<std::size_t>(n), M(0));
  M* t = total.data();  // indexed by column
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = first_row; i < n; ++i) {
      const M* r = m.r.data() + i * n;
      const std::int64_t diag = std::clamp(i, begin, end);  // split at the diagonal, if here
      const bool here = diag == i && i < end;
      const M t_self = here ? t[i] : M(0);
      add_positive(r, t, begin, end);
      if (here) t[i] = t_self + r[i];  // the diagonal adds r(k,k) itself
    }
  });
}

template <class S, class M>
std::int64_t update_availabilities_fused(ApMatrices<S, M>& m, const std::vector<M>& total,
                                         double damping, bool next, std::vector<M>& next_total,
                                         std::vector<char>& exemplar, int threads) {
  const std::int64_t n = m.n;
  const M keep = static_cast<M>(damping);
  const M take = static_cast<M>(1 - damping);
  exemplar.assign(static_cast<std::size_t>(n), 0);
  if (next) next_total.assign(static_cast<std::size_t>(n), M(0));
  std::int64_t summed = 0;
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<M> sum(static_cast<std::size_t>(n));
    const M* t = total.data();
    for (std::int64_t i = begin; i < end; ++i) {
      const S* s = m.s.data() + i * n;
      M* a = m.a.data() + i * n;
      M* r = m.r.data() + i * n;
      // scikit-learn keeps -a_new: max(r+ - total, 0) off the diagonal, r(k,k) - total on it.
      const M a_self = a[i] * keep - (r[i] - t[i]) * take;
      availability_row(s, a, r, t, n, keep, take, sum.data());
      a[i] = a_self;
      sum[i] = a_self + static_cast<M>(s[i]);
      exemplar[i] = a[i] + r[i] > 0;
      // The next iteration's responsibilities of row i, while it is in cache.
      if (!next) continue;
      responsibility_row(s, a, r, n, damping, sum, false);
      // The first block's rows come first in numpy's axis-0 sum: add them now, in order.
      if (begin != 0) continue;
      M* nt = next_total.data();
      const M t_self = nt[i];
      add_positive(r, nt, 0, n);
      nt[i] = t_self + r[i];
    }
    if (next && begin == 0) summed = end;
  });
  return summed;
}

template <class S, class M>
std::vector<std::int64_t> exemplar_labels(const ApMatrices<S, M>& m,
                                          const std::vector<std::int64_t>& candidates,
                                          int threads) {
  std::vector<std::int64_t> exemplars = candidates;
  const std::vector<std::int64_t> first = assign(m, exemplars, threads);
  std::vector<std::vector<std::int64_t>> members(exemplars.size());
  for (std::int64_t i = 0; i < m.n; ++i) members[first[i]].push_back(i);
  std::vector<S> sums;  // in S's precision, as numpy sums S's own dtype
  for (std::size_t k = 0; k < exemplars.size(); ++k) {
    const std::vector<std::int64_t>& ii = members[k];
    // The member with the largest summed similarity to its cluster; rows summed in order.
    sums.assign(ii.size(), S(0));
    for (std::int64_t row : ii) {
      const S* s = m.s.data() + row * m.n;
      for (std::size_t j = 0; j < ii.size(); ++j) sums[j] += s[ii[j]];
    }
    exemplars[k] = ii[first_argmax(sums.data(), static_cast<std::int64_t>(sums.size()))];
  }
  const std::vector<std::int64_t> second = assign(m, exemplars, threads);
  std::vector<std::int64_t> labels(static_cast<std::size_t>(m.n));
  for (std::int64_t i = 0; i < m.n; ++i) labels[i] = exemplars[second[i]];
  return labels;
}

template void update_responsibilities(ApMatrices<float, float>&, double, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<float, float>&,
                                                   const std::vector<std::int64_t>&, int);
template void update_responsibilities(ApMatrices<float, double>&, double, int);
template void column_totals(const ApMatrices<float, double>&, std::vector<double>&, std::int64_t,
                            int);
template std::int64_t update_availabilities_fused(ApMatrices<float, double>&,
                                                  const std::vector<double>&, double, bool,
                                                  std::vector<double>&, std::vector<char>&, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<float, double>&,
                                                   const std::vector<std::int64_t>&, int);
template void update_responsibilities(ApMatrices<double, double>&, double, int);
template void column_totals(const ApMatrices<double, double>&, std::vector<double>&, std::int64_t,
                            int);
template std::int64_t update_availabilities_fused(ApMatrices<double, double>&,
                                                  const std::vector<double>&, double, bool,
                                                  std::vector<double>&, std::vector<char>&, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<double, double>&,
                                                   const std::vector<std::int64_t>&, int);

}  // namespace posetree
