// DTW against a hand-computed example and against a plain recursion over all warping paths.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>
#include <limits>

#include "encoder_test_data.h"
#include "posetree/encoder/dtw.h"

using namespace posetree;
using namespace posetree::encoder;

namespace {

// The definition itself: the cheapest of the three predecessors, memoized recursion.
double naive_dtw(const std::vector<float>& a, int n, const std::vector<float>& b, int m, int dim,
                 const std::function<bool(int, int)>& allowed) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> memo(n * m, -1);
  std::function<double(int, int)> D = [&](int i, int j) -> double {
    if (i < 0 || j < 0 || !allowed(i, j)) return inf;
    double& slot = memo[i * m + j];
    if (slot >= 0) return slot;
    double cost = 0;
    for (int d = 0; d < dim; ++d) cost += std::pow(double(a[i * dim + d]) - b[j * dim + d], 2);
    cost = std::sqrt(cost);
    const double before =
        (i == 0 && j == 0) ? 0 : std::min({D(i - 1, j), D(i, j - 1), D(i - 1, j - 1)});
    return slot = before + cost;
  };
  return D(n - 1, m - 1);
}

}  // namespace

TEST_CASE("DTW of a hand-computed example", "[encoder][dtw]") {
  // 1-d sequences a = 0 1 2, b = 0 2: best path (0,0) (1,0)|(1,1) (2,1): costs 0 + 1 + 0 = 1.
  const std::vector<float> a = {0, 1, 2};
  const std::vector<float> b = {0, 2};
  CHECK(dtw_distance({a.data(), 3}, {b.data(), 2}, 1) == Approx(1.0));
  // 2-d frames: a single frame each, the Euclidean distance (3-4-5).
  const std::vector<float> p = {0, 0};
  const std::vector<float> q = {3, 4};
  CHECK(dtw_distance({p.data(), 1}, {q.data(), 1}, 2) == Approx(5.0));
  // A repeated frame costs nothing extra to warp: a a b vs a b.
  const std::vector<float> x = {1, 1, 5};
  const std::vector<float> y = {1, 5};
  CHECK(dtw_distance({x.data(), 3}, {y.data(), 2}, 1) == 0.0);
  // A band of 0 on equal lengths is the frame-by-frame sum (0 + 1 + 0); free warping reaches 0.
  const std::vector<float> u = {0, 0, 1};
  const std::vector<float> v = {0, 1, 1};
  CHECK(dtw_distance({u.data(), 3}, {v.data(), 3}, 1, 0) == Approx(1.0));
  CHECK(dtw_distance({u.data(), 3}, {v.data(), 3}, 1) == 0.0);
}

TEST_CASE("DTW equals the naive recursion, with and without a band", "[encoder][dtw]") {
  const int dim = 48;
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 5 + trial % 7;
    const int m = 4 + (trial * 5) % 9;
    const std::vector<float> a = test::synthetic_motion(n, dim, 100 + trial);
    const std::vector<float> b = test::synthetic_motion(m, dim, 200 + trial);
    for (int band : {-1, 0, 1, 3}) {
      auto allowed = [&](int i, int j) {
        if (band < 0) return true;
        // |i/(n-1) - j/(m-1)| <= band / (max(n, m) - 1), in exact rational form.
        const long long off = (long long)i * std::max(m - 1, 1) - (long long)j * std::max(n - 1, 1);
        return std::llabs(off) <= (long long)band * std::max({n - 1, m - 1, 1});
      };
      INFO("n " << n << " m " << m << " band " << band);
      CHECK(dtw_distance({a.data(), n}, {b.data(), m}, dim, band) ==
            Approx(naive_dtw(a, n, b, m, dim, allowed)).epsilon(1e-12));
    }
  }
}

TEST_CASE("the threaded DTW matrix is symmetric and matches pairwise DTW", "[encoder][dtw]") {
  const int dim = 48;
  std::vector<std::vector<float>> data;
  std::vector<PoseWindow> windows;
  for (int k = 0; k < 9; ++k) data.push_back(test::synthetic_motion(20 + k, dim, 300 + k));
  for (int k = 0; k < 9; ++k) windows.push_back({data[k].data(), 20 + k});
  Result<std::vector<double>> one = dtw_distance_matrix(windows, dim, 5, 1);
  Result<std::vector<double>> two = dtw_distance_matrix(windows, dim, 5, 2);
  REQUIRE((one.ok() && two.ok()));
  CHECK(one.value() == two.value());
  for (int i = 0; i < 9; ++i) {
    CHECK(one.value()[i * 9 + i] == 0.0);
    for (int j = 0; j < 9; ++j) {
      CHECK(one.value()[i * 9 + j] == dtw_distance(windows[i], windows[j], dim, 5));
    }
  }
  // Symmetric under swapping the windows, also for unequal lengths under a band.
  CHECK(dtw_distance(windows[1], windows[7], dim, 2) ==
        dtw_distance(windows[7], windows[1], dim, 2));
  windows[3].frames = 0;
  CHECK_FALSE(dtw_distance_matrix(windows, dim).ok());
}
