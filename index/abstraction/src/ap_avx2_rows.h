// AVX2 row loops of dense AP with float32 similarities and double messages (4 lanes where the
// SSE2 loops of ap_kernels.cpp have 2). The same IEEE operations on each element, no FMA, so
// they give the same bits: labels stay scikit-learn's. Used only when the CPU has AVX2.
#pragma once

#include <cstdint>
#include <limits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define POSETREE_AP_AVX2_ROWS 1

namespace posetree::avx2 {

inline bool available() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}

// The largest of v[0, count) (-inf when empty); max is exact in any order.
__attribute__((target("avx2"))) inline double max_of(const double* v, std::int64_t count) {
  const __m256d low = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
  __m256d lane[4] = {low, low, low, low};
  std::int64_t k = 0;
  for (; k + 16 <= count; k += 16) {
    for (int j = 0; j < 4; ++j) lane[j] = _mm256_max_pd(_mm256_loadu_pd(v + k + 4 * j), lane[j]);
  }
  double out[16];
  for (int j = 0; j < 4; ++j) _mm256_storeu_pd(out + 4 * j, lane[j]);
  double best = -std::numeric_limits<double>::infinity();
  for (double x : out) best = x > best ? x : best;
  for (; k < count; ++k) best = v[k] > best ? v[k] : best;
  return best;
}

// The first k with v[k] == y (count when none).
__attribute__((target("avx2"))) inline std::int64_t first_equal(const double* v, std::int64_t count,
                                                                double y) {
  const __m256d want = _mm256_set1_pd(y);
  std::int64_t k = 0;
  for (; k + 4 <= count; k += 4) {
    if (_mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(v + k), want, _CMP_EQ_OQ)) != 0) break;
  }
  for (; k < count; ++k) {
    if (v[k] == y) return k;
  }
  return count;
}

// v = a + s over [0, n).
__attribute__((target("avx2"))) inline void add_row(const double* a, const float* s, double* v,
                                                    std::int64_t n) {
  std::int64_t k = 0;
  for (; k + 4 <= n; k += 4) {
    _mm256_storeu_pd(v + k,
                     _mm256_add_pd(_mm256_loadu_pd(a + k), _mm256_cvtps_pd(_mm_loadu_ps(s + k))));
  }
  for (; k < n; ++k) v[k] = a[k] + static_cast<double>(s[k]);
}

// r = r * keep + (s - y) * take over [0, n).
__attribute__((target("avx2"))) inline void damp_row(const float* s, double* r, std::int64_t n,
                                                     double keep, double take, double y) {
  const __m256d kk = _mm256_set1_pd(keep), tt = _mm256_set1_pd(take), yy = _mm256_set1_pd(y);
  std::int64_t k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256d keep_r = _mm256_mul_pd(_mm256_loadu_pd(r + k), kk);
    const __m256d sk = _mm256_cvtps_pd(_mm_loadu_ps(s + k));
    _mm256_storeu_pd(r + k, _mm256_add_pd(keep_r, _mm256_mul_pd(_mm256_sub_pd(sk, yy), tt)));
  }
  for (; k < n; ++k) r[k] = r[k] * keep + (static_cast<double>(s[k]) - y) * take;
}

// a = a * keep - max(max(r, 0) - t, 0) * take and sum = a + s over [0, n).
__attribute__((target("avx2"))) inline void availability_row(const float* s, double* a,
                                                             const double* r, const double* t,
                                                             std::int64_t n, double keep,
                                                             double take, double* sum) {
  const __m256d kk = _mm256_set1_pd(keep), tt = _mm256_set1_pd(take);
  const __m256d zero = _mm256_setzero_pd();
  std::int64_t k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m256d rp = _mm256_max_pd(zero, _mm256_loadu_pd(r + k));
    const __m256d drop = _mm256_max_pd(zero, _mm256_sub_pd(rp, _mm256_loadu_pd(t + k)));
    const __m256d an =
        _mm256_sub_pd(_mm256_mul_pd(_mm256_loadu_pd(a + k), kk), _mm256_mul_pd(drop, tt));
    _mm256_storeu_pd(a + k, an);
    _mm256_storeu_pd(sum + k, _mm256_add_pd(an, _mm256_cvtps_pd(_mm_loadu_ps(s + k))));
  }
  for (; k < n; ++k) {
    const double rp = r[k] < 0.0 ? 0.0 : r[k];  // std::max(r, 0.0), to the bit
    const double d = rp - t[k];
    a[k] = a[k] * keep - (d < 0.0 ? 0.0 : d) * take;
    sum[k] = a[k] + static_cast<double>(s[k]);
  }
}

// t += max(r, 0) over [begin, end).
__attribute__((target("avx2"))) inline void add_positive(const double* r, double* t,
                                                         std::int64_t begin, std::int64_t end) {
  const __m256d zero = _mm256_setzero_pd();
  std::int64_t k = begin;
  for (; k + 4 <= end; k += 4) {
    _mm256_storeu_pd(
        t + k, _mm256_add_pd(_mm256_loadu_pd(t + k), _mm256_max_pd(zero, _mm256_loadu_pd(r + k))));
  }
  for (; k < end; ++k) t[k] += r[k] < 0.0 ? 0.0 : r[k];
}

}  // namespace posetree::avx2

#endif
