#include "similarity_rows.h"

#include <algorithm>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/skeleton16.h"

#if defined(__x86_64__)
#include <immintrin.h>
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps(), which -Wmaybe-uninitialized flags.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#endif

// Why the vector kernels give pose_similarity's bits: b - a is a - b negated exactly, so its square
// is the same; the squares add as (dx * dx + dy * dy) + dz * dz with no FMA (this file is built
// with -ffp-contract=off); max(sq, worst) keeps worst unless sq > worst, as std::max(worst, sq)
// does; sqrt is correctly rounded in both; the sign flip is an xor, as unary minus is.

namespace posetree {
namespace {

using Rows = void (*)(const float*, const float*, std::int64_t, std::int64_t, int, float*);

void rows_scalar(const float* poses, const float*, std::int64_t n, std::int64_t first, int rows,
                 float* s) {
  for (std::int64_t i = first; i < first + rows; ++i) {
    const float* a = poses + i * kPoseFloats;
    for (std::int64_t j = i + 1; j < n; ++j) {
      s[(i - first) * n + j] = pose_similarity(a, poses + j * kPoseFloats);
    }
  }
}

#if defined(__x86_64__)

// Lanes [lo, hi) of a block starting at column j0 that row i keeps: i < j < n.
inline void kept_lanes(std::int64_t i, std::int64_t j0, std::int64_t n, int lanes, int& lo,
                       int& hi) {
  lo = static_cast<int>(std::clamp<std::int64_t>(i + 1 - j0, 0, lanes));
  hi = static_cast<int>(std::clamp<std::int64_t>(n - j0, 0, lanes));
}

template <int R>
__attribute__((target("avx512f"))) void rows_avx512(const float* poses, const float* blocks,
                                                    std::int64_t n, std::int64_t first, float* s) {
  const float* a = poses + first * kPoseFloats;
  const __m512i sign = _mm512_set1_epi32(static_cast<int>(0x80000000u));
  for (std::int64_t b = (first + 1) / kBlockLanes; b * kBlockLanes < n; ++b) {
    const float* block = blocks + b * kPoseFloats * kBlockLanes;
    __m512 worst[R];
    for (int r = 0; r < R; ++r) worst[r] = _mm512_setzero_ps();
    for (int v = 0; v < kJointCount; ++v) {
      const __m512 bx = _mm512_loadu_ps(block + (3 * v) * kBlockLanes);
      const __m512 by = _mm512_loadu_ps(block + (3 * v + 1) * kBlockLanes);
      const __m512 bz = _mm512_loadu_ps(block + (3 * v + 2) * kBlockLanes);
      for (int r = 0; r < R; ++r) {
        const float* ar = a + r * kPoseFloats + 3 * v;
        const __m512 dx = _mm512_sub_ps(bx, _mm512_set1_ps(ar[0]));
        const __m512 dy = _mm512_sub_ps(by, _mm512_set1_ps(ar[1]));
        const __m512 dz = _mm512_sub_ps(bz, _mm512_set1_ps(ar[2]));
        const __m512 sq = _mm512_add_ps(_mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy)),
                                        _mm512_mul_ps(dz, dz));
        worst[r] = _mm512_max_ps(sq, worst[r]);
      }
    }
    for (int r = 0; r < R; ++r) {
      const std::int64_t i = first + r, j0 = b * kBlockLanes;
      int lo, hi;
      kept_lanes(i, j0, n, kBlockLanes, lo, hi);
      if (lo >= hi) continue;
      const __mmask16 keep = static_cast<__mmask16>(((1u << hi) - 1) & ~((1u << lo) - 1));
      const __m512i root = _mm512_castps_si512(_mm512_sqrt_ps(worst[r]));
      _mm512_mask_storeu_ps(s + r * n + j0, keep,
                            _mm512_castsi512_ps(_mm512_xor_si512(root, sign)));
    }
  }
}

template <int R>
__attribute__((target("avx2"))) void rows_avx2(const float* poses, const float* blocks,
                                               std::int64_t n, std::int64_t first, float* s) {
  const float* a = poses + first * kPoseFloats;
  const __m256 sign = _mm256_set1_ps(-0.0f);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (std::int64_t j0 = (first + 1) / 8 * 8; j0 < n; j0 += 8) {
    // Half h of block b: the 8 lanes at j0 = 16 b + 8 h.
    const float* half = blocks + (j0 / kBlockLanes) * kPoseFloats * kBlockLanes + j0 % kBlockLanes;
    __m256 worst[R];
    for (int r = 0; r < R; ++r) worst[r] = _mm256_setzero_ps();
    for (int v = 0; v < kJointCount; ++v) {
      const __m256 bx = _mm256_loadu_ps(half + (3 * v) * kBlockLanes);
      const __m256 by = _mm256_loadu_ps(half + (3 * v + 1) * kBlockLanes);
      const __m256 bz = _mm256_loadu_ps(half + (3 * v + 2) * kBlockLanes);
      for (int r = 0; r < R; ++r) {
        const float* ar = a + r * kPoseFloats + 3 * v;
        const __m256 dx = _mm256_sub_ps(bx, _mm256_set1_ps(ar[0]));
        const __m256 dy = _mm256_sub_ps(by, _mm256_set1_ps(ar[1]));
        const __m256 dz = _mm256_sub_ps(bz, _mm256_set1_ps(ar[2]));
        const __m256 sq = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                        _mm256_mul_ps(dz, dz));
        worst[r] = _mm256_max_ps(sq, worst[r]);
      }
    }
    for (int r = 0; r < R; ++r) {
      const std::int64_t i = first + r;
      int lo, hi;
      kept_lanes(i, j0, n, 8, lo, hi);
      if (lo >= hi) continue;
      const __m256 sim = _mm256_xor_ps(_mm256_sqrt_ps(worst[r]), sign);
      const __m256i keep = _mm256_and_si256(_mm256_cmpgt_epi32(lane, _mm256_set1_epi32(lo - 1)),
                                            _mm256_cmpgt_epi32(_mm256_set1_epi32(hi), lane));
      _mm256_maskstore_ps(s + r * n + j0, keep, sim);
    }
  }
}

// kRowsAtOnce rows with one kernel, fewer (the matrix's last rows) one at a time.
template <void (*Full)(const float*, const float*, std::int64_t, std::int64_t, float*),
          void (*One)(const float*, const float*, std::int64_t, std::int64_t, float*)>
void rows_vector(const float* poses, const float* blocks, std::int64_t n, std::int64_t first,
                 int rows, float* s) {
  if (rows == kRowsAtOnce) return Full(poses, blocks, n, first, s);
  for (int r = 0; r < rows; ++r) One(poses, blocks, n, first + r, s + r * n);
}

#endif

Rows rows_of(RowsKernel kernel) {
#if defined(__x86_64__)
  if (kernel == RowsKernel::kAvx512) return rows_vector<rows_avx512<kRowsAtOnce>, rows_avx512<1>>;
  if (kernel == RowsKernel::kAvx2) return rows_vector<rows_avx2<kRowsAtOnce>, rows_avx2<1>>;
#endif
  (void)kernel;
  return rows_scalar;
}

RowsKernel best_kernel() {
  if (rows_kernel_available(RowsKernel::kAvx512)) return RowsKernel::kAvx512;
  if (rows_kernel_available(RowsKernel::kAvx2)) return RowsKernel::kAvx2;
  return RowsKernel::kScalar;
}

}  // namespace

std::vector<float> pose_blocks(const float* poses, std::int64_t n) {
  const std::int64_t count = (n + kBlockLanes - 1) / kBlockLanes;
  std::vector<float> blocks(static_cast<std::size_t>(count * kPoseFloats * kBlockLanes), 0.0f);
  for (std::int64_t j = 0; j < n; ++j) {
    float* block = blocks.data() + (j / kBlockLanes) * kPoseFloats * kBlockLanes + j % kBlockLanes;
    for (int c = 0; c < kPoseFloats; ++c) block[c * kBlockLanes] = poses[j * kPoseFloats + c];
  }
  return blocks;
}

bool rows_kernel_available(RowsKernel kernel) {
#if defined(__x86_64__)
  if (kernel == RowsKernel::kAvx512) return __builtin_cpu_supports("avx512f");
  if (kernel == RowsKernel::kAvx2) return __builtin_cpu_supports("avx2");
#endif
  return kernel == RowsKernel::kScalar;
}

void similarity_rows(const float* poses, const float* blocks, std::int64_t n, std::int64_t first,
                     int rows, float* s) {
  static const Rows kernel = rows_of(best_kernel());
  kernel(poses, blocks, n, first, rows, s);
}

void similarity_rows_with(RowsKernel kernel, const float* poses, const float* blocks,
                          std::int64_t n, std::int64_t first, int rows, float* s) {
  rows_of(kernel)(poses, blocks, n, first, rows, s);
}

}  // namespace posetree
