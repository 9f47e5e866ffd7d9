#include "ap_float_pass.h"

#include <algorithm>
#include <limits>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define POSETREE_AP_AVX2 1
#endif

#include "posetree/core/parallel_blocks.h"

namespace posetree {
namespace {

// The row loops, plain C++. The AVX2 ones below do the same IEEE operations on each element
// (no FMA), so both give the same bits; std::max(x, c) is _mm256_max_ps(c, x).
struct Plain {
  static void availabilities(const float* s, float* a, const float* r, const float* t,
                             std::int64_t n, float keep, float take, float* sum) {
    for (std::int64_t k = 0; k < n; ++k) {
      a[k] = a[k] * keep - std::max(std::max(r[k], 0.0f) - t[k], 0.0f) * take;
      sum[k] = a[k] + s[k];
    }
  }
  // Eight lanes, so that the compare chain is not one long dependency; max is exact in any order.
  static float max_of(const float* v, std::int64_t count) {
    float lane[8];
    std::fill(lane, lane + 8, -std::numeric_limits<float>::infinity());
    std::int64_t k = 0;
    for (; k + 8 <= count; k += 8) {
      for (int j = 0; j < 8; ++j) lane[j] = v[k + j] > lane[j] ? v[k + j] : lane[j];
    }
    for (; k < count; ++k) lane[0] = v[k] > lane[0] ? v[k] : lane[0];
    float best = lane[0];
    for (int j = 1; j < 8; ++j) best = lane[j] > best ? lane[j] : best;
    return best;
  }
  static std::int64_t first_equal(const float* v, std::int64_t count, float y) {
    std::int64_t k = 0;
    while (k < count && !(v[k] == y)) ++k;
    return k;
  }
  // r <- keep * r + (s - y) * take over [from, to), adding max(r, 0) to the partial totals.
  static void responsibilities(const float* s, float* r, double* p, std::int64_t from,
                               std::int64_t to, float keep, float take, float y) {
    for (std::int64_t k = from; k < to; ++k) {
      r[k] = r[k] * keep + (s[k] - y) * take;
      p[k] += static_cast<double>(std::max(r[k], 0.0f));
    }
  }
};

#if defined(POSETREE_AP_AVX2)
struct Avx2 {
  __attribute__((target("avx2"))) static void availabilities(const float* s, float* a,
                                                             const float* r, const float* t,
                                                             std::int64_t n, float keep, float take,
                                                             float* sum) {
    const __m256 kk = _mm256_set1_ps(keep), tt = _mm256_set1_ps(take);
    const __m256 zero = _mm256_setzero_ps();
    std::int64_t k = 0;
    for (; k + 8 <= n; k += 8) {
      const __m256 rp = _mm256_max_ps(zero, _mm256_loadu_ps(r + k));
      const __m256 drop = _mm256_max_ps(zero, _mm256_sub_ps(rp, _mm256_loadu_ps(t + k)));
      const __m256 an =
          _mm256_sub_ps(_mm256_mul_ps(_mm256_loadu_ps(a + k), kk), _mm256_mul_ps(drop, tt));
      _mm256_storeu_ps(a + k, an);
      _mm256_storeu_ps(sum + k, _mm256_add_ps(an, _mm256_loadu_ps(s + k)));
    }
    Plain::availabilities(s + k, a + k, r + k, t + k, n - k, keep, take, sum + k);
  }
  __attribute__((target("avx2"))) static float max_of(const float* v, std::int64_t count) {
    const __m256 low = _mm256_set1_ps(-std::numeric_limits<float>::infinity());
    __m256 lane[4] = {low, low, low, low};
    std::int64_t k = 0;
    for (; k + 32 <= count; k += 32) {
      for (int j = 0; j < 4; ++j) lane[j] = _mm256_max_ps(_mm256_loadu_ps(v + k + 8 * j), lane[j]);
    }
    float out[32];
    for (int j = 0; j < 4; ++j) _mm256_storeu_ps(out + 8 * j, lane[j]);
    float best = out[0];
    for (int j = 1; j < 32; ++j) best = out[j] > best ? out[j] : best;
    for (; k < count; ++k) best = v[k] > best ? v[k] : best;
    return best;
  }
  __attribute__((target("avx2"))) static std::int64_t first_equal(const float* v,
                                                                  std::int64_t count, float y) {
    const __m256 want = _mm256_set1_ps(y);
    std::int64_t k = 0;
    for (; k + 8 <= count; k += 8) {
      if (_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(v + k), want, _CMP_EQ_OQ)) != 0) break;
    }
    return k + Plain::first_equal(v + k, count - k, y);
  }
  __attribute__((target("avx2"))) static void responsibilities(const float* s, float* r, double* p,
                                                               std::int64_t from, std::int64_t to,
                                                               float keep, float take, float y) {
    const __m256 kk = _mm256_set1_ps(keep), tt = _mm256_set1_ps(take), yy = _mm256_set1_ps(y);
    const __m256 zero = _mm256_setzero_ps();
    std::int64_t k = from;
    for (; k + 8 <= to; k += 8) {
      const __m256 keep_r = _mm256_mul_ps(_mm256_loadu_ps(r + k), kk);
      const __m256 rn =
          _mm256_add_ps(keep_r, _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(s + k), yy), tt));
      _mm256_storeu_ps(r + k, rn);
      const __m256 rp = _mm256_max_ps(zero, rn);
      const __m256d lo = _mm256_cvtps_pd(_mm256_castps256_ps128(rp));
      const __m256d hi = _mm256_cvtps_pd(_mm256_extractf128_ps(rp, 1));
      _mm256_storeu_pd(p + k, _mm256_add_pd(_mm256_loadu_pd(p + k), lo));
      _mm256_storeu_pd(p + k + 4, _mm256_add_pd(_mm256_loadu_pd(p + k + 4), hi));
    }
    Plain::responsibilities(s, r, p, k, to, keep, take, y);
  }
};
#endif

// Row i: availabilities from the totals t, the exemplar test, then (when `next`) the next
// responsibilities, whose max(r, 0) (r itself on the diagonal) go to the partial totals p.
template <class K>
void fused_row(const float* s, float* a, float* r, const float* t, std::int64_t n, std::int64_t i,
               float keep, float take, bool next, float* sum, double* p, char& exemplar) {
  // scikit-learn keeps -a_new: max(r+ - total, 0) off the diagonal, r(k,k) - total on it.
  const float a_self = a[i] * keep - (r[i] - t[i]) * take;
  K::availabilities(s, a, r, t, n, keep, take, sum);
  a[i] = a_self;
  sum[i] = a_self + s[i];
  exemplar = a[i] + r[i] > 0;
  if (!next) return;
  const float y = K::max_of(sum, n);
  const std::int64_t best = K::first_equal(sum, n, y);
  // The runner-up excludes only position `best`, so a tie for the maximum gives y2 == y.
  const float y2 = std::max(K::max_of(sum, best), K::max_of(sum + best + 1, n - best - 1));
  const float r_best = r[best] * keep + (s[best] - y2) * take;
  const std::int64_t lo = std::min(best, i), hi = std::max(best, i);
  K::responsibilities(s, r, p, 0, lo, keep, take, y);
  K::responsibilities(s, r, p, lo + 1, hi, keep, take, y);
  K::responsibilities(s, r, p, hi + 1, n, keep, take, y);
  if (best != i) {
    r[i] = r[i] * keep + (s[i] - y) * take;
    p[i] += static_cast<double>(r[i]);
  }
  r[best] = r_best;
  p[best] += static_cast<double>(best == i ? r_best : std::max(r_best, 0.0f));
}

using RowFn = void (*)(const float*, float*, float*, const float*, std::int64_t, std::int64_t,
                       float, float, bool, float*, double*, char&);

RowFn pick_row() {
#if defined(POSETREE_AP_AVX2)
  if (__builtin_cpu_supports("avx2")) return fused_row<Avx2>;
#endif
  return fused_row<Plain>;
}

std::int64_t block_begin(std::int64_t b, std::int64_t n) {
  return b * n / ApFloatPass::kBlocks;
}

}  // namespace

ApFloatPass::ApFloatPass(std::int64_t n, int threads)
    : n_(n),
      threads_(threads),
      totals_(static_cast<std::size_t>(n)),
      partial_(static_cast<std::size_t>(kBlocks * n)),
      sum_(static_cast<std::size_t>(kBlocks * n)) {}

void ApFloatPass::start(const ApMatrices<float, float>& m) {
  const std::int64_t n = n_;
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    for (std::int64_t b = first; b < last; ++b) {
      double* p = partial_.data() + b * n;
      std::fill(p, p + n, 0.0);
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        const float* r = m.r.data() + i * n;
        for (std::int64_t k = 0; k < i; ++k) p[k] += static_cast<double>(std::max(r[k], 0.0f));
        p[i] += static_cast<double>(r[i]);
        for (std::int64_t k = i + 1; k < n; ++k) p[k] += static_cast<double>(std::max(r[k], 0.0f));
      }
    }
  });
  combine();
}

void ApFloatPass::iterate(ApMatrices<float, float>& m, double damping, bool next,
                          std::vector<char>& exemplar) {
  static const RowFn row = pick_row();
  const std::int64_t n = n_;
  const float keep = static_cast<float>(damping);
  const float take = static_cast<float>(1 - damping);
  exemplar.resize(static_cast<std::size_t>(n));
  parallel_blocks(kBlocks, threads_, [&](std::int64_t first, std::int64_t last) {
    float* sum = sum_.data() + first * n;  // this thread's row of a + s
    for (std::int64_t b = first; b < last; ++b) {
      double* p = partial_.data() + b * n;
      std::fill(p, p + n, 0.0);
      for (std::int64_t i = block_begin(b, n); i < block_begin(b + 1, n); ++i) {
        row(m.s.data() + i * n, m.a.data() + i * n, m.r.data() + i * n, totals_.data(), n, i, keep,
            take, next, sum, p, exemplar[i]);
      }
    }
  });
  if (next) combine();
}

void ApFloatPass::combine() {
  double* total = partial_.data();  // block 0's row, then the others added in block order
  for (std::int64_t b = 1; b < kBlocks; ++b) {
    const double* p = partial_.data() + b * n_;
    for (std::int64_t k = 0; k < n_; ++k) total[k] += p[k];
  }
  for (std::int64_t k = 0; k < n_; ++k) totals_[k] = static_cast<float>(total[k]);
}

}  // namespace posetree
