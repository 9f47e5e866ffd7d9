#include "posetree/encoder/dtw.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <thread>

namespace posetree::encoder {
namespace {

double frame_distance(const float* x, const float* y, int dim) {
  double s = 0;
  for (int d = 0; d < dim; ++d) {
    const double e = static_cast<double>(x[d]) - y[d];
    s += e * e;
  }
  return std::sqrt(s);
}

bool in_band(int i, int j, int n, int m, int band) {
  if (band < 0) return true;
  // Distance from the diagonal (0, 0)-(n - 1, m - 1) in frames of the longer window, so that
  // dtw(a, b) == dtw(b, a).
  const long long off = static_cast<long long>(i) * std::max(m - 1, 1) -
                        static_cast<long long>(j) * std::max(n - 1, 1);
  return std::llabs(off) <= static_cast<long long>(band) * std::max({n - 1, m - 1, 1});
}

}  // namespace

double dtw_distance(const PoseWindow& a, const PoseWindow& b, int dim, int band) {
  const int n = a.frames;
  const int m = b.frames;
  const double inf = std::numeric_limits<double>::infinity();
  if (n < 1 || m < 1) return inf;
  // Two rows of the cumulative cost suffice: D(i, j) needs rows i and i - 1 only.
  std::vector<double> prev(m, inf), cur(m, inf);
  for (int i = 0; i < n; ++i) {
    std::fill(cur.begin(), cur.end(), inf);
    for (int j = 0; j < m; ++j) {
      if (!in_band(i, j, n, m, band)) continue;
      double best;
      if (i == 0 && j == 0) {
        best = 0;
      } else {
        best = inf;
        if (i > 0) best = std::min(best, prev[j]);
        if (j > 0) best = std::min(best, cur[j - 1]);
        if (i > 0 && j > 0) best = std::min(best, prev[j - 1]);
      }
      if (best < inf) {
        cur[j] = best + frame_distance(a.poses + static_cast<std::size_t>(i) * dim,
                                       b.poses + static_cast<std::size_t>(j) * dim, dim);
      }
    }
    std::swap(prev, cur);
  }
  return prev[m - 1];
}

Result<std::vector<double>> dtw_distance_matrix(const std::vector<PoseWindow>& windows, int dim,
                                                int band, int threads) {
  if (dim < 1) return Error{"dtw: pose dimension must be positive"};
  if (threads < 1) return Error{"dtw: threads must be at least 1"};
  for (std::size_t k = 0; k < windows.size(); ++k) {
    if (windows[k].frames < 1 || windows[k].poses == nullptr) {
      return Error{"dtw: window " + std::to_string(k) + " is empty"};
    }
  }
  const std::size_t n = windows.size();
  std::vector<double> out(n * n, 0.0);
  // Rows are handed out one at a time: row i costs n - i - 1 distances, so static halves would
  // leave one thread idle.
  std::atomic<std::size_t> next_row{0};
  auto work = [&]() {
    for (std::size_t i = next_row++; i < n; i = next_row++) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const double d = dtw_distance(windows[i], windows[j], dim, band);
        out[i * n + j] = d;
        out[j * n + i] = d;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return out;
}

}  // namespace posetree::encoder
