// The implicit AP pass's row loops (ap_implicit_pass.cpp): a row's largest two g + s, its first
// argmax, and its columns at or above a threshold, in plain C++ and in AVX2 with the same IEEE
// operations on each element (no FMA), so both give the same bits.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "ap_avx2_rows.h"

namespace posetree::implicit_rows {

// The largest and second largest of a row's a + s (a tie for the largest gives both the same),
// kept in four lanes: max and min are exact in any order, so any lane split gives the same two.
struct Top2 {
  double m1[4], m2[4];
  Top2() {
    std::fill(m1, m1 + 4, -std::numeric_limits<double>::infinity());
    std::fill(m2, m2 + 4, -std::numeric_limits<double>::infinity());
  }
  void add(double x, int lane = 0) {
    const double low = m1[lane] < x ? m1[lane] : x;
    m2[lane] = m2[lane] < low ? low : m2[lane];
    m1[lane] = m1[lane] < x ? x : m1[lane];
  }
  // y: the largest; y2: the largest once one instance of y is left out.
  void result(double& y, double& y2) const {
    int top = 0;
    for (int j = 1; j < 4; ++j) {
      if (m1[j] > m1[top]) top = j;
    }
    y = m1[top];
    y2 = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < 4; ++j) {
      y2 = std::max(y2, m2[j]);
      if (j != top) y2 = std::max(y2, m1[j]);
    }
  }
};

// The row loops, plain C++. The AVX2 ones below do the same IEEE operations on each element
// (no FMA), so both give the same bits.
struct Plain {
  // Untracked columns (a = g, the column's common availability): g + s into top, over [from, to).
  static void availabilities(const float* s, const double* g, std::int64_t from, std::int64_t to,
                             Top2& top) {
    for (std::int64_t k = from; k < to; ++k) top.add(g[k] + static_cast<double>(s[k]));
  }
  // The first k in [from, to) with g + s == y (to when none).
  static std::int64_t first_equal(const float* s, const double* g, std::int64_t from,
                                  std::int64_t to, double y) {
    std::int64_t k = from;
    while (k < to && !(g[k] + static_cast<double>(s[k]) == y)) ++k;
    return k;
  }
  // The k in [from, to) with s >= low, appended in order.
  static void near_zero(const float* s, std::vector<std::int64_t>& out, std::int64_t from,
                        std::int64_t to, float low) {
    for (std::int64_t k = from; k < to; ++k) {
      if (s[k] >= low) out.push_back(k);
    }
  }
};

#if defined(POSETREE_AP_AVX2_ROWS)
struct Avx2 {
  __attribute__((target("avx2"))) static void availabilities(const float* s, const double* g,
                                                             std::int64_t from, std::int64_t to,
                                                             Top2& top) {
    // Two sets of lanes, so that the max chains overlap; merged as top-2 of the union.
    __m256d m1 = _mm256_loadu_pd(top.m1), m2 = _mm256_loadu_pd(top.m2);
    const __m256d low = _mm256_set1_pd(-std::numeric_limits<double>::infinity());
    __m256d n1 = low, n2 = low;
    std::int64_t k = from;
    for (; k + 8 <= to; k += 8) {
      const __m256d v = _mm256_add_pd(_mm256_loadu_pd(g + k), _mm256_cvtps_pd(_mm_loadu_ps(s + k)));
      const __m256d w =
          _mm256_add_pd(_mm256_loadu_pd(g + k + 4), _mm256_cvtps_pd(_mm_loadu_ps(s + k + 4)));
      m2 = _mm256_max_pd(m2, _mm256_min_pd(m1, v));
      m1 = _mm256_max_pd(m1, v);
      n2 = _mm256_max_pd(n2, _mm256_min_pd(n1, w));
      n1 = _mm256_max_pd(n1, w);
    }
    // Per lane: the largest two of {m1, m2, n1, n2} (m1 >= m2, n1 >= n2).
    m2 = _mm256_max_pd(_mm256_max_pd(m2, n2), _mm256_min_pd(m1, n1));
    m1 = _mm256_max_pd(m1, n1);
    for (; k + 4 <= to; k += 4) {
      const __m256d v = _mm256_add_pd(_mm256_loadu_pd(g + k), _mm256_cvtps_pd(_mm_loadu_ps(s + k)));
      m2 = _mm256_max_pd(m2, _mm256_min_pd(m1, v));
      m1 = _mm256_max_pd(m1, v);
    }
    _mm256_storeu_pd(top.m1, m1);
    _mm256_storeu_pd(top.m2, m2);
    Plain::availabilities(s, g, k, to, top);
  }
  __attribute__((target("avx2"))) static void near_zero(const float* s,
                                                        std::vector<std::int64_t>& out,
                                                        std::int64_t from, std::int64_t to,
                                                        float low) {
    const __m256 lo = _mm256_set1_ps(low);
    std::int64_t k = from;
    for (; k + 8 <= to; k += 8) {
      const int near = _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(s + k), lo, _CMP_GE_OQ));
      if (near == 0) continue;
      for (int j = 0; j < 8; ++j) {
        if (near >> j & 1) out.push_back(k + j);
      }
    }
    Plain::near_zero(s, out, k, to, low);
  }
  __attribute__((target("avx2"))) static std::int64_t first_equal(const float* s, const double* g,
                                                                  std::int64_t from,
                                                                  std::int64_t to, double y) {
    const __m256d want = _mm256_set1_pd(y);
    std::int64_t k = from;
    for (; k + 4 <= to; k += 4) {
      const __m256d v = _mm256_add_pd(_mm256_loadu_pd(g + k), _mm256_cvtps_pd(_mm_loadu_ps(s + k)));
      if (_mm256_movemask_pd(_mm256_cmp_pd(v, want, _CMP_EQ_OQ)) != 0) break;
    }
    return Plain::first_equal(s, g, k, to, y);
  }
};
#endif

inline bool use_avx2() {
#if defined(POSETREE_AP_AVX2_ROWS)
  return avx2::available();
#else
  return false;
#endif
}

}  // namespace posetree::implicit_rows
