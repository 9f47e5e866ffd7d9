#include "posetree/abstraction/pose_similarity.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "populated_zeros.h"
#include "posetree/core/parallel_blocks.h"
#include "posetree/core/skeleton16.h"
#include "similarity_rows.h"

namespace posetree {
namespace {

// Tile edge for mirroring the upper triangle: keeps both the read and the write side in cache.
constexpr std::int64_t kTile = 64;

// Runs work(k) for k in [0, count) on `threads` threads, each taking the next k when it is free.
template <class Fn>
void share_out(std::int64_t count, int threads, Fn&& work) {
  std::atomic<std::int64_t> next{0};
  parallel_blocks(std::max(1, threads), threads, [&](std::int64_t, std::int64_t) {
    for (std::int64_t k = next.fetch_add(1); k < count; k = next.fetch_add(1)) work(k);
  });
}

}  // namespace

float pose_similarity(const float* a, const float* b) {
  float worst = 0;
  for (int v = 0; v < kJointCount; ++v) {
    const float dx = a[3 * v] - b[3 * v];
    const float dy = a[3 * v + 1] - b[3 * v + 1];
    const float dz = a[3 * v + 2] - b[3 * v + 2];
    // sqrt is monotonic, so one sqrt of the largest square gives the same bits as the max of sqrts.
    // similarity_rows.cpp's vector kernels repeat these operations in this order: keep them alike.
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return -std::sqrt(worst);
}

std::vector<float> similarity_matrix(const float* poses, std::int64_t n, int threads) {
  std::vector<float> s;
  populated_zeros(s, static_cast<std::size_t>(n * n), threads);
  const std::vector<float> blocks = pose_blocks(poses, n);
  // Groups of rows, the longest first, go to whichever thread is free: the triangle's rows shrink.
  share_out((n + kRowsAtOnce - 1) / kRowsAtOnce, threads, [&](std::int64_t g) {
    const std::int64_t first = g * kRowsAtOnce;
    const int rows = static_cast<int>(std::min<std::int64_t>(kRowsAtOnce, n - first));
    similarity_rows(poses, blocks.data(), n, first, rows, s.data() + first * n);
  });
  // Tile row ti mirrors ti + 1 tiles, so these too are shared out longest first.
  const std::int64_t tiles = (n + kTile - 1) / kTile;
  share_out(tiles, threads, [&](std::int64_t k) {
    const std::int64_t ti = tiles - 1 - k;
    for (std::int64_t tj = 0; tj <= ti; ++tj) {
      for (std::int64_t i = ti * kTile; i < std::min(n, (ti + 1) * kTile); ++i) {
        for (std::int64_t j = tj * kTile; j < std::min(i, (tj + 1) * kTile); ++j) {
          s[i * n + j] = s[j * n + i];
        }
      }
    }
  });
  return s;
}

}  // namespace posetree
