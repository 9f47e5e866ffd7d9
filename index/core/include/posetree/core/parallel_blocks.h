// Splits [0, n) into one contiguous block per thread; each block's work must be independent.
#pragma once

#include <algorithm>
#include <cstdint>
#include <thread>
#include <vector>

namespace posetree {

// Runs fn(begin, end) on `threads` contiguous blocks of [0, n), the first on the calling thread.
template <class Fn>
void parallel_blocks(std::int64_t n, int threads, Fn&& fn) {
  const std::int64_t t = std::max<std::int64_t>(1, std::min<std::int64_t>(threads, n));
  const std::int64_t step = (n + t - 1) / t;
  std::vector<std::thread> pool;
  for (std::int64_t b = step; b < n; b += step) {
    pool.emplace_back([&fn, b, step, n] { fn(b, std::min(n, b + step)); });
  }
  if (n > 0) fn(std::int64_t{0}, std::min(n, step));
  for (std::thread& th : pool) th.join();
}

}  // namespace posetree
