// Benchmark: dense AP's scikit-learn noise on an n x n float32 matrix, the sequential LegacyNormal
// loop beside the pipelined add_sklearn_noise at 1, 2, ... threads; checks they agree bit for bit.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "posetree/core/process_stats.h"
#include "sklearn_noise.h"

using posetree::Stopwatch;

int main(int argc, char** argv) {
  const std::int64_t n = argc > 1 ? std::atoll(argv[1]) : 10000;
  const int max_threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::int64_t count = n * n;
  std::vector<float> input(static_cast<std::size_t>(count));
  // Similarity-like values: negative, with many exact ties (4093 distinct values).
  for (std::int64_t i = 0; i < count; ++i)
    input[i] = -static_cast<float>((i * 7919) % 4093) * 0.25f;
  std::vector<float> expected = input;
  Stopwatch sequential;
  posetree::add_sklearn_noise_sequential(expected.data(), count, 0);
  std::printf("n %lld (%lld entries)\nsequential LegacyNormal: %.3f s\n", static_cast<long long>(n),
              static_cast<long long>(count), sequential.seconds());
  int failures = 0;
  for (int threads = 1; threads <= max_threads; ++threads) {
    std::vector<float> s = input;  // the copy is outside the timing, as the first touch
    Stopwatch pipelined;
    posetree::add_sklearn_noise(s.data(), count, 0, threads);
    const double seconds = pipelined.seconds();
    const bool same = std::memcmp(s.data(), expected.data(), s.size() * sizeof(float)) == 0;
    failures += same ? 0 : 1;
    std::printf("pipelined, %d thread(s): %.3f s, %s\n", threads, seconds,
                same ? "same bits" : "DIFFERENT BITS");
  }
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
