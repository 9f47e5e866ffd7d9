#include "fma_peak.h"

#include <immintrin.h>

#include <chrono>

#if defined(__GNUC__) && !defined(__clang__)
// GCC 12's AVX-512 intrinsics start from _mm512_undefined_ps(), which -Wmaybe-uninitialized flags.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace {

// Twelve chains hide the FMA latency (4-5 cycles) on two or more pipes.
constexpr int kChains = 12;
constexpr long kRounds = 1 << 22;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

__attribute__((target("avx2,fma"))) double run_avx2(double seconds) {
  __m256 acc[kChains];
  for (int j = 0; j < kChains; ++j) acc[j] = _mm256_set1_ps(static_cast<float>(j));
  const __m256 a = _mm256_set1_ps(0.999999f);
  const __m256 b = _mm256_set1_ps(1e-7f);
  double best = 0;
  const auto begin = std::chrono::steady_clock::now();
  while (seconds_since(begin) < seconds) {
    const auto start = std::chrono::steady_clock::now();
    for (long r = 0; r < kRounds; ++r) {
      for (int j = 0; j < kChains; ++j) acc[j] = _mm256_fmadd_ps(acc[j], a, b);
    }
    const double flops = 2.0 * 8 * kChains * kRounds / seconds_since(start);
    if (flops > best) best = flops;
  }
  float sink = 0;
  for (int j = 0; j < kChains; ++j) sink += _mm256_cvtss_f32(acc[j]);
  return sink == 12345.0f ? 0 : best;  // keeps the chains alive
}

__attribute__((target("avx512f"))) double run_avx512(double seconds) {
  __m512 acc[kChains];
  for (int j = 0; j < kChains; ++j) acc[j] = _mm512_set1_ps(static_cast<float>(j));
  const __m512 a = _mm512_set1_ps(0.999999f);
  const __m512 b = _mm512_set1_ps(1e-7f);
  double best = 0;
  const auto begin = std::chrono::steady_clock::now();
  while (seconds_since(begin) < seconds) {
    const auto start = std::chrono::steady_clock::now();
    for (long r = 0; r < kRounds; ++r) {
      for (int j = 0; j < kChains; ++j) acc[j] = _mm512_fmadd_ps(acc[j], a, b);
    }
    const double flops = 2.0 * 16 * kChains * kRounds / seconds_since(start);
    if (flops > best) best = flops;
  }
  float sink = 0;
  float lanes[16];
  for (int j = 0; j < kChains; ++j) {
    _mm512_storeu_ps(lanes, acc[j]);
    sink += lanes[0];
  }
  return sink == 12345.0f ? 0 : best;
}

}  // namespace

double fma_peak_avx2(double seconds) {
  if (!__builtin_cpu_supports("avx2") || !__builtin_cpu_supports("fma")) return 0;
  return run_avx2(seconds);
}

double fma_peak_avx512(double seconds) {
  if (!__builtin_cpu_supports("avx512f")) return 0;
  return run_avx512(seconds);
}
