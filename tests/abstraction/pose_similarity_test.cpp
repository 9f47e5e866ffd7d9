// The vectorized similarity matrix and the radix-selected median against the plain definitions,
// bit for bit: AP's labels follow scikit-learn's only while these agree exactly.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/skeleton16.h"
#include "similarity_rows.h"

using namespace posetree;

namespace {

std::vector<float> random_poses(std::int64_t n, unsigned seed, float scale = 1.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<float> poses(static_cast<std::size_t>(n * kPoseFloats));
  for (float& v : poses) v = u(rng);
  return poses;
}

template <class T>
auto bits_of(T x) {
  std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t> u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// Pairs whose entry differs in any bit from pose_similarity (0 on the diagonal); 0 when all agree.
std::int64_t differing_pairs(const std::vector<float>& s, const std::vector<float>& poses,
                             std::int64_t n) {
  std::int64_t bad = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = 0; j < n; ++j) {
      const float want =
          i == j ? 0.0f : pose_similarity(&poses[i * kPoseFloats], &poses[j * kPoseFloats]);
      bad += bits_of(s[i * n + j]) != bits_of(want);
    }
  }
  return bad;
}

// The median as the definition says: sort the upper triangle, take the middle (or middle two).
template <class T>
double sorted_median(const std::vector<T>& s, std::int64_t n) {
  std::vector<T> upper;
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = i + 1; j < n; ++j) upper.push_back(s[i * n + j]);
  }
  std::sort(upper.begin(), upper.end());
  const std::size_t m = upper.size();
  if (m % 2 == 1) return static_cast<double>(upper[m / 2]);
  return (static_cast<double>(upper[m / 2 - 1]) + static_cast<double>(upper[m / 2])) / 2;
}

// A symmetric n x n matrix with the upper triangle taken from `pick`, and a diagonal far above
// every entry, so a median that read it would be wrong.
template <class T, class Pick>
std::vector<T> symmetric(std::int64_t n, Pick pick) {
  std::vector<T> s(static_cast<std::size_t>(n * n), T(1e30));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t j = i + 1; j < n; ++j) s[i * n + j] = s[j * n + i] = pick();
  }
  return s;
}

// off_diagonal_median on 1, 2 and 3 threads, each compared with the sorted reference's bits.
template <class T>
void check_median(const std::vector<T>& s, std::int64_t n) {
  const double want = sorted_median(s, n);
  for (int threads : {1, 2, 3}) {
    const double got = off_diagonal_median(s.data(), n, threads);
    INFO("n " << n << ", threads " << threads << ", want " << want << ", got " << got);
    CHECK(bits_of(got) == bits_of(want));
  }
}

}  // namespace

TEST_CASE("similarity matrix has pose_similarity's bits on every pair", "[ap][similarity]") {
  for (std::int64_t n : {1, 2, 3, 15, 16, 17, 31, 33, 203}) {
    const std::vector<float> poses = random_poses(n, static_cast<unsigned>(n) + 1);
    for (int threads : {1, 2, 3}) {
      INFO("n " << n << ", threads " << threads);
      CHECK(differing_pairs(similarity_matrix(poses.data(), n, threads), poses, n) == 0);
    }
  }
  // Metres apart and millimetres apart: large squares, and squares near float's smallest.
  for (float scale : {1e3f, 1e-20f}) {
    const std::vector<float> poses = random_poses(50, 9, scale);
    CHECK(differing_pairs(similarity_matrix(poses.data(), 50, 2), poses, 50) == 0);
  }
}

TEST_CASE("similarity matrix keeps pose_similarity's -0 for equal frames", "[ap][similarity]") {
  // Every frame three times over, and one frame that differs from its copy in the last bit.
  const std::int64_t n = 3 * 23;
  std::vector<float> poses;
  const std::vector<float> some = random_poses(23, 4);
  for (int copy = 0; copy < 3; ++copy) poses.insert(poses.end(), some.begin(), some.end());
  poses[5 * kPoseFloats + 7] = std::nextafter(poses[5 * kPoseFloats + 7], 2.0f);
  const std::vector<float> s = similarity_matrix(poses.data(), n, 2);
  CHECK(differing_pairs(s, poses, n) == 0);
  CHECK(bits_of(s[0 * n + 23]) == bits_of(-0.0f));
  CHECK(bits_of(s[23 * n + 23]) == bits_of(0.0f));
  CHECK(s[5 * n + 28] < 0.0f);
  const std::vector<float> same(static_cast<std::size_t>(20 * kPoseFloats), 0.25f);
  CHECK(differing_pairs(similarity_matrix(same.data(), 20, 2), same, 20) == 0);
}

TEST_CASE("every similarity row kernel gives pose_similarity's bits", "[ap][similarity]") {
  const std::int64_t n = 203;
  const std::vector<float> poses = random_poses(n, 77);
  const std::vector<float> blocks = pose_blocks(poses.data(), n);
  for (RowsKernel kernel : {RowsKernel::kScalar, RowsKernel::kAvx2, RowsKernel::kAvx512}) {
    if (!rows_kernel_available(kernel)) continue;
    // Groups of 1 to kRowsAtOnce rows, so both the grouped and the single-row paths run.
    std::vector<float> s(static_cast<std::size_t>(n * n), 0.0f);
    for (std::int64_t first = 0, rows = 1; first < n;
         first += rows, rows = rows % kRowsAtOnce + 1) {
      rows = std::min<std::int64_t>(rows, n - first);
      similarity_rows_with(kernel, poses.data(), blocks.data(), n, first, static_cast<int>(rows),
                           s.data() + first * n);
    }
    for (std::int64_t i = 0; i < n; ++i) {
      for (std::int64_t j = 0; j < i; ++j) s[i * n + j] = s[j * n + i];
    }
    INFO("kernel " << static_cast<int>(kernel));
    CHECK(differing_pairs(s, poses, n) == 0);
  }
}

TEST_CASE("off-diagonal median equals the sorted triangle's for odd and even counts",
          "[ap][median]") {
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(-3.0f, 1.0f);
  // Triangles of 1, 3, 6, 10, 15, ... entries: odd and even counts; from 129 rows (8,256 entries)
  // on by radix passes, below by selection.
  for (std::int64_t n : {2, 3, 4, 5, 6, 7, 8, 40, 101, 127, 128, 129, 130, 363}) {
    check_median(symmetric<float>(n, [&] { return u(rng); }), n);
    check_median(symmetric<double>(n, [&] { return static_cast<double>(u(rng)) / 3; }), n);
  }
  const std::vector<float> poses = random_poses(203, 5);
  check_median(similarity_matrix(poses.data(), 203, 2), 203);
}

TEST_CASE("off-diagonal median of equal values, zeros and far-apart middles", "[ap][median]") {
  check_median(symmetric<float>(9, [] { return -0.75f; }), 9);
  check_median(symmetric<float>(400, [] { return -0.75f; }), 400);
  check_median(symmetric<double>(8, [] { return 2.5; }), 8);
  // Only -0 (what pose_similarity gives equal frames) beside negatives: the median is -0's bits.
  std::mt19937 rng(3);
  for (std::int64_t n : {4, 5, 30, 400}) {
    check_median(symmetric<float>(n, [&] { return rng() % 3 == 0 ? -1.5f : -0.0f; }), n);
    check_median(symmetric<float>(n, [&] { return rng() % 4 == 0 ? -0.0f : -0.125f; }), n);
  }
  // -0 and +0 mixed compare equal, so any of them is a right middle: check the value only.
  for (std::int64_t n : {4, 5, 31}) {
    const std::vector<float> s = symmetric<float>(n, [&] {
      const int r = static_cast<int>(rng() % 4);
      return r == 0 ? -0.0f : r == 1 ? 0.0f : r == 2 ? -2.0f : 0.5f;
    });
    CHECK(off_diagonal_median(s.data(), n, 2) == sorted_median(s, n));
  }
  // Middle values in different radix buckets: half the entries one value, half another.
  int flip = 0;
  check_median(symmetric<float>(4, [&] { return ++flip % 2 ? -1.0f : 7.0f; }), 4);
  check_median(symmetric<double>(4, [&] { return ++flip % 2 ? -1e-300 : 1e300; }), 4);
  check_median(symmetric<float>(5, [&] { return ++flip % 2 ? -3.0f : -2.9999998f; }), 5);
  CHECK(off_diagonal_median<float>(nullptr, 0) == 0.0);
  CHECK(off_diagonal_median(symmetric<float>(1, [] { return 1.0f; }).data(), 1) == 0.0);
}
