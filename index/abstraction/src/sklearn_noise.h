// scikit-learn's tie-breaking noise for dense AP, drawn as numpy does, over several threads.
#pragma once

#include <cstdint>

namespace posetree {

// Normal pairs a pipeline chunk carries (it covers twice as many matrix entries): ~200 KB of draws.
inline constexpr std::int64_t kNoisePairsPerChunk = 8192;

// s[i] += (eps * s[i] + tiny * 100) * N(0, 1), i < count, in numpy's precision and with the draws
// of RandomState(seed).standard_normal(count); one thread draws, all apply; same bits for any
// count.
void add_sklearn_noise(float* s, std::int64_t count, std::uint32_t seed, int threads,
                       std::int64_t pairs_per_chunk = kNoisePairsPerChunk);
void add_sklearn_noise(double* s, std::int64_t count, std::uint32_t seed, int threads,
                       std::int64_t pairs_per_chunk = kNoisePairsPerChunk);

// The same noise one LegacyNormal draw at a time: the slow, obvious reference for tests and
// benches.
void add_sklearn_noise_sequential(float* s, std::int64_t count, std::uint32_t seed);
void add_sklearn_noise_sequential(double* s, std::int64_t count, std::uint32_t seed);

}  // namespace posetree
