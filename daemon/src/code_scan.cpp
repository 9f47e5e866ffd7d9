#include "code_scan.h"

#include <algorithm>

#if defined(__x86_64__)
#include <immintrin.h>
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps(), which -Wmaybe-uninitialized flags.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#endif

#include "posetree/format/index_contents.h"

namespace posetree::daemon::detail {
namespace {

static_assert(kCodeDimension % 32 == 0, "the kernels take codes 32 floats at a time");

// Every kernel's last step for one code: its result, and the range the selection's buckets span.
inline void record(float total, std::int64_t frame, Workspace::Scored& out, ScoreRange& range) {
  out = {total, static_cast<std::int32_t>(frame)};
  range.lowest = std::min(range.lowest, total);
  range.highest = std::max(range.highest, total);
}

// Eight running sums, so the compiler vectorizes it without -ffast-math (any CPU).
template <int kLanes>
void score_run_lanes(const float* __restrict codes, std::int64_t first, std::int64_t count,
                     const float* __restrict query, Workspace::Scored* out, ScoreRange& range) {
  for (std::int64_t i = 0; i < count; ++i) {
    const float* c = codes + i * kCodeDimension;
    float sum[kLanes] = {};
    for (int d = 0; d < kCodeDimension; d += kLanes) {
      for (int j = 0; j < kLanes; ++j) {
        const float x = c[d + j] - query[d + j];
        sum[j] += x * x;
      }
    }
    float total = 0;
    for (int j = 0; j < kLanes; ++j) total += sum[j];
    record(total, first + i, out[i], range);
  }
}

#if defined(__x86_64__)
__attribute__((target("avx2"))) void score_run_avx2(const float* codes, std::int64_t first,
                                                    std::int64_t count, const float* query,
                                                    Workspace::Scored* out, ScoreRange& range) {
  score_run_lanes<8>(codes, first, count, query, out, range);
}

// The whole query stays in eight registers; the scan is then bound by reading the codes.
__attribute__((target("avx512f"))) void score_run_avx512(const float* codes, std::int64_t first,
                                                         std::int64_t count, const float* query,
                                                         Workspace::Scored* out,
                                                         ScoreRange& range) {
  constexpr int kRegisters = kCodeDimension / 16;
  __m512 q[kRegisters];
  for (int j = 0; j < kRegisters; ++j) q[j] = _mm512_loadu_ps(query + 16 * j);
  for (std::int64_t i = 0; i < count; ++i) {
    const float* c = codes + i * kCodeDimension;
    __m512 even = _mm512_setzero_ps();
    __m512 odd = _mm512_setzero_ps();
    for (int j = 0; j < kRegisters; j += 2) {
      const __m512 x = _mm512_sub_ps(_mm512_loadu_ps(c + 16 * j), q[j]);
      even = _mm512_add_ps(even, _mm512_mul_ps(x, x));
      const __m512 y = _mm512_sub_ps(_mm512_loadu_ps(c + 16 * j + 16), q[j + 1]);
      odd = _mm512_add_ps(odd, _mm512_mul_ps(y, y));
    }
    const float total = _mm512_reduce_add_ps(_mm512_add_ps(even, odd));
    record(total, first + i, out[i], range);
  }
}
#endif

// The quantized scan: level q of dimension d stands for offset[d] + step[d] q, so its difference
// from the query is step[d] q - query_offset[d].
template <int kLanes>
void score_quantized_lanes(const std::uint8_t* __restrict codes, const float* __restrict step,
                           std::int64_t first, std::int64_t count,
                           const float* __restrict query_offset, Workspace::Scored* out,
                           ScoreRange& range) {
  for (std::int64_t i = 0; i < count; ++i) {
    const std::uint8_t* c = codes + i * kCodeDimension;
    float sum[kLanes] = {};
    for (int d = 0; d < kCodeDimension; d += kLanes) {
      for (int j = 0; j < kLanes; ++j) {
        const float x = step[d + j] * static_cast<float>(c[d + j]) - query_offset[d + j];
        sum[j] += x * x;
      }
    }
    float total = 0;
    for (int j = 0; j < kLanes; ++j) total += sum[j];
    record(total, first + i, out[i], range);
  }
}

#if defined(__x86_64__)
__attribute__((target("avx2,fma"))) void score_quantized_avx2(
    const std::uint8_t* codes, const float* step, std::int64_t first, std::int64_t count,
    const float* query_offset, Workspace::Scored* out, ScoreRange& range) {
  for (std::int64_t i = 0; i < count; ++i) {
    const std::uint8_t* c = codes + i * kCodeDimension;
    __m256 even = _mm256_setzero_ps();
    __m256 odd = _mm256_setzero_ps();
    for (int d = 0; d < kCodeDimension; d += 16) {
      const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(c + d));
      const __m256 lo = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
      const __m256 hi = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(bytes, 8)));
      const __m256 x =
          _mm256_fmsub_ps(lo, _mm256_loadu_ps(step + d), _mm256_loadu_ps(query_offset + d));
      const __m256 y =
          _mm256_fmsub_ps(hi, _mm256_loadu_ps(step + d + 8), _mm256_loadu_ps(query_offset + d + 8));
      even = _mm256_fmadd_ps(x, x, even);
      odd = _mm256_fmadd_ps(y, y, odd);
    }
    const __m256 s = _mm256_add_ps(even, odd);
    __m128 t = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps(s, 1));
    t = _mm_add_ps(t, _mm_movehl_ps(t, t));
    t = _mm_add_ss(t, _mm_movehdup_ps(t));
    const float total = _mm_cvtss_f32(t);
    record(total, first + i, out[i], range);
  }
}

// Steps and offsets stay in sixteen registers; a code is eight 16-byte loads.
__attribute__((target("avx512f"))) void score_quantized_avx512(
    const std::uint8_t* codes, const float* step, std::int64_t first, std::int64_t count,
    const float* query_offset, Workspace::Scored* out, ScoreRange& range) {
  constexpr int kRegisters = kCodeDimension / 16;
  __m512 s[kRegisters], q[kRegisters];
  for (int j = 0; j < kRegisters; ++j) {
    s[j] = _mm512_loadu_ps(step + 16 * j);
    q[j] = _mm512_loadu_ps(query_offset + 16 * j);
  }
  for (std::int64_t i = 0; i < count; ++i) {
    const std::uint8_t* c = codes + i * kCodeDimension;
    __m512 even = _mm512_setzero_ps();
    __m512 odd = _mm512_setzero_ps();
    for (int j = 0; j < kRegisters; j += 2) {
      const __m512 a = _mm512_cvtepi32_ps(
          _mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 16 * j))));
      const __m512 b = _mm512_cvtepi32_ps(
          _mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(c + 16 * j + 16))));
      const __m512 x = _mm512_fmsub_ps(a, s[j], q[j]);
      const __m512 y = _mm512_fmsub_ps(b, s[j + 1], q[j + 1]);
      even = _mm512_fmadd_ps(x, x, even);
      odd = _mm512_fmadd_ps(y, y, odd);
    }
    const float total = _mm512_reduce_add_ps(_mm512_add_ps(even, odd));
    record(total, first + i, out[i], range);
  }
}
#endif

using ScoreRun = void (*)(const float*, std::int64_t, std::int64_t, const float*,
                          Workspace::Scored*, ScoreRange&);
using ScoreQuantized = void (*)(const std::uint8_t*, const float*, std::int64_t, std::int64_t,
                                const float*, Workspace::Scored*, ScoreRange&);

ScoreQuantized best_quantized_kernel() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return score_quantized_avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return score_quantized_avx2;
#endif
  return score_quantized_lanes<8>;
}

ScoreRun best_kernel() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return score_run_avx512;
  if (__builtin_cpu_supports("avx2")) return score_run_avx2;
#endif
  return score_run_lanes<8>;
}

}  // namespace

void score_run(const float* codes, std::int64_t first, std::int64_t count, const float* query,
               Workspace::Scored* out, ScoreRange& range) {
  static const ScoreRun kernel = best_kernel();
  kernel(codes, first, count, query, out, range);
}

void score_run_quantized(const std::uint8_t* codes, const float* step, std::int64_t first,
                         std::int64_t count, const float* query_offset, Workspace::Scored* out,
                         ScoreRange& range) {
  static const ScoreQuantized kernel = best_quantized_kernel();
  kernel(codes, step, first, count, query_offset, out, range);
}

}  // namespace posetree::daemon::detail
