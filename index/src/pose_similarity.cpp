#include "posetree/pose_similarity.h"

#include <algorithm>
#include <cmath>

#include "parallel_blocks.h"
#include "posetree/skeleton16.h"

namespace posetree {
namespace {

// Tile edge for mirroring the upper triangle: keeps both the read and the write side in cache.
constexpr std::int64_t kTile = 64;

}  // namespace

float pose_similarity(const float* a, const float* b) {
  float worst = 0;
  for (int v = 0; v < kJointCount; ++v) {
    const float dx = a[3 * v] - b[3 * v];
    const float dy = a[3 * v + 1] - b[3 * v + 1];
    const float dz = a[3 * v + 2] - b[3 * v + 2];
    // sqrt is monotonic, so one sqrt of the largest square gives the same bits as the max of sqrts.
    worst = std::max(worst, dx * dx + dy * dy + dz * dz);
  }
  return -std::sqrt(worst);
}

std::vector<float> similarity_matrix(const float* poses, std::int64_t n, int threads) {
  std::vector<float> s(static_cast<std::size_t>(n * n), 0.0f);
  // Row i computes j > i only; interleaving rows over threads would balance better, but contiguous
  // blocks keep the code plain and the triangle is cheap beside the AP iterations.
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) {
      const float* a = poses + i * kPoseFloats;
      float* row = s.data() + i * n;
      for (std::int64_t j = i + 1; j < n; ++j) row[j] = pose_similarity(a, poses + j * kPoseFloats);
    }
  });
  const std::int64_t tiles = (n + kTile - 1) / kTile;
  parallel_blocks(tiles, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t ti = begin; ti < end; ++ti) {
      for (std::int64_t tj = 0; tj <= ti; ++tj) {
        for (std::int64_t i = ti * kTile; i < std::min(n, (ti + 1) * kTile); ++i) {
          for (std::int64_t j = tj * kTile; j < std::min(i, (tj + 1) * kTile); ++j) {
            s[i * n + j] = s[j * n + i];
          }
        }
      }
    }
  });
  return s;
}

template <class T>
double off_diagonal_median(const T* s, std::int64_t n, std::vector<T>& scratch) {
  if (n < 2) return 0;
  // The matrix is symmetric, so the upper triangle has the same median as all n(n-1) entries.
  scratch.clear();
  scratch.reserve(static_cast<std::size_t>(n * (n - 1) / 2));
  for (std::int64_t i = 0; i < n; ++i) {
    scratch.insert(scratch.end(), s + i * n + i + 1, s + (i + 1) * n);
  }
  const std::size_t m = scratch.size();
  const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(scratch.begin(), mid, scratch.end());
  const double upper = static_cast<double>(*mid);
  if (m % 2 == 1) return upper;
  const double lower = static_cast<double>(*std::max_element(scratch.begin(), mid));
  return (lower + upper) / 2;
}

template double off_diagonal_median<float>(const float*, std::int64_t, std::vector<float>&);
template double off_diagonal_median<double>(const double*, std::int64_t, std::vector<double>&);

}  // namespace posetree
