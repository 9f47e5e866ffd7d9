#include "posetree/similarity_graph.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

#include "parallel_blocks.h"
#include "posetree/pose_similarity.h"
#include "posetree/pose_vp_tree.h"
#include "posetree/skeleton16.h"

namespace posetree {
namespace {

// Row i meets n - 1 - i pairs, so rows go to threads in folded pairs (q, n - 1 - q): equal work.
template <class Fn>
void for_rows_balanced(std::int64_t n, int threads, Fn&& fn) {
  parallel_blocks((n + 1) / 2, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t q = begin; q < end; ++q) {
      fn(begin, q);
      if (n - 1 - q != q) fn(begin, n - 1 - q);
    }
  });
}

// Distances are >= +0 floats, so their bit patterns sort as they do.
std::uint32_t key_of(float similarity) {
  const float d = -similarity;
  std::uint32_t bits;
  std::memcpy(&bits, &d, sizeof bits);
  return bits;
}

float similarity_of(std::uint32_t key) {
  float d;
  std::memcpy(&d, &key, sizeof d);
  return -d;
}

constexpr std::size_t kRadix = std::size_t{1} << 16;

// The key at 0-based rank `rank` of `counts` (a histogram), and how many keys lie below its bin.
std::pair<std::uint32_t, std::int64_t> bin_at(const std::vector<std::int64_t>& counts,
                                              std::int64_t rank) {
  std::int64_t seen = 0;
  for (std::size_t b = 0; b < counts.size(); ++b) {
    if (seen + counts[b] > rank) return {static_cast<std::uint32_t>(b), seen};
    seen += counts[b];
  }
  return {static_cast<std::uint32_t>(counts.size() - 1), seen};
}

SimilarityGraph union_graph(const float* poses, std::int64_t n, std::int64_t kk,
                            const std::vector<std::int64_t>& nearest) {
  // Union of both directions, so that the graph is symmetric: counted, filled, sorted per row.
  std::vector<std::int64_t> begin(static_cast<std::size_t>(n + 1), 0);
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t q = 0; q < kk; ++q) {
      ++begin[i + 1];
      ++begin[nearest[i * kk + q] + 1];
    }
  }
  for (std::int64_t i = 0; i < n; ++i) begin[i + 1] += begin[i];
  std::vector<std::int64_t> fill(begin.begin(), begin.end() - 1);
  std::vector<std::int64_t> both(static_cast<std::size_t>(begin[n]));
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t q = 0; q < kk; ++q) {
      const std::int64_t j = nearest[i * kk + q];
      both[fill[i]++] = j;
      both[fill[j]++] = i;
    }
  }
  SimilarityGraph g;
  g.n = n;
  g.row_begin.reserve(static_cast<std::size_t>(n + 1));
  g.row_begin.push_back(0);
  for (std::int64_t i = 0; i < n; ++i) {
    const auto b = both.begin() + begin[i], e = both.begin() + begin[i + 1];
    std::sort(b, e);
    const auto last = std::unique(b, e);
    for (auto it = b; it != last; ++it) {
      g.column.push_back(*it);
      g.similarity.push_back(pose_similarity(poses + i * kPoseFloats, poses + *it * kPoseFloats));
    }
    g.row_begin.push_back(static_cast<std::int64_t>(g.column.size()));
  }
  return g;
}

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finalizer
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The median of values[0, m) as off_diagonal_median takes it (mean of the two middle ones).
double middle_of(std::vector<float>& values) {
  const std::size_t m = values.size();
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(m / 2);
  std::nth_element(values.begin(), mid, values.end());
  const double upper = static_cast<double>(*mid);
  if (m % 2 == 1) return upper;
  return (static_cast<double>(*std::max_element(values.begin(), mid)) + upper) / 2;
}

}  // namespace

SimilarityGraph knn_similarity_graph_brute_force(const float* poses, std::int64_t n, int k,
                                                 int threads) {
  const std::int64_t kk = std::min<std::int64_t>(k, std::max<std::int64_t>(n - 1, 0));
  std::vector<std::int64_t> nearest(static_cast<std::size_t>(n * kk));
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<std::pair<float, std::int64_t>> row;
    for (std::int64_t i = begin; i < end; ++i) {
      row.clear();
      for (std::int64_t j = 0; j < n; ++j) {
        if (j != i)
          row.emplace_back(-pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats), j);
      }
      std::partial_sort(row.begin(), row.begin() + kk, row.end());
      for (std::int64_t q = 0; q < kk; ++q) nearest[i * kk + q] = row[q].second;
    }
  });
  return union_graph(poses, n, kk, nearest);
}

SimilarityGraph knn_similarity_graph(const float* poses, std::int64_t n, int k, int threads) {
  const std::int64_t kk = std::min<std::int64_t>(k, std::max<std::int64_t>(n - 1, 0));
  std::vector<std::int64_t> nearest(static_cast<std::size_t>(n * kk));
  if (kk > 0) {
    const PoseVpTree tree(poses, n);
    parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
      for (std::int64_t i = begin; i < end; ++i) {
        const std::vector<std::pair<float, std::int64_t>> row = tree.nearest(
            poses + i * kPoseFloats, static_cast<int>(kk), i, i - kk / 2 - 1, i + kk / 2 + 2);
        for (std::int64_t q = 0; q < kk; ++q) nearest[i * kk + q] = row[q].second;
      }
    });
  }
  return union_graph(poses, n, kk, nearest);
}

double exact_median_similarity(const float* poses, std::int64_t n, int threads) {
  if (n < 2) return 0;
  const std::int64_t m = n * (n - 1) / 2;
  const std::int64_t ranks[2] = {(m - 1) / 2, m / 2};  // 0-based middle ranks of the distances
  const std::int64_t blocks = std::max<std::int64_t>(1, std::min<std::int64_t>(threads, n));
  // Pass 1: a histogram of the keys' high 16 bits, one per thread block, keyed by its first row.
  std::map<std::int64_t, std::vector<std::int64_t>> high;
  const std::int64_t step = ((n + 1) / 2 + blocks - 1) / blocks;
  for (std::int64_t b = 0; b < (n + 1) / 2; b += step) high[b].assign(kRadix, 0);
  const auto pairs_of_row = [&](std::int64_t i, auto&& fn) {
    const float* a = poses + i * kPoseFloats;
    for (std::int64_t j = i + 1; j < n; ++j)
      fn(key_of(pose_similarity(a, poses + j * kPoseFloats)));
  };
  for_rows_balanced(n, threads, [&](std::int64_t block, std::int64_t i) {
    std::vector<std::int64_t>& h = high.at(block);
    pairs_of_row(i, [&](std::uint32_t key) { ++h[key >> 16]; });
  });
  std::vector<std::int64_t> total(kRadix, 0);
  for (auto& [block, h] : high) {
    for (std::size_t b = 0; b < kRadix; ++b) total[b] += h[b];
  }
  std::pair<std::uint32_t, std::int64_t> bin[2] = {bin_at(total, ranks[0]),
                                                   bin_at(total, ranks[1])};
  // Pass 2: within each middle rank's high bin, a histogram of the low 16 bits.
  std::map<std::int64_t, std::vector<std::int64_t>> low;
  for (auto& [block, h] : high) low[block].assign(2 * kRadix, 0);
  for_rows_balanced(n, threads, [&](std::int64_t block, std::int64_t i) {
    std::vector<std::int64_t>& h = low.at(block);
    pairs_of_row(i, [&](std::uint32_t key) {
      for (int r = 0; r < 2; ++r) {
        if ((key >> 16) == bin[r].first) ++h[r * kRadix + (key & 0xffff)];
      }
    });
  });
  double middle[2];
  for (int r = 0; r < 2; ++r) {
    std::vector<std::int64_t> counts(kRadix, 0);
    for (auto& [block, h] : low) {
      for (std::size_t b = 0; b < kRadix; ++b) counts[b] += h[r * kRadix + b];
    }
    const std::uint32_t key = (bin[r].first << 16) | bin_at(counts, ranks[r] - bin[r].second).first;
    middle[r] = static_cast<double>(similarity_of(key));
  }
  return (middle[0] + middle[1]) / 2;
}

MedianEstimate median_similarity(const float* poses, std::int64_t n, int threads,
                                 std::int64_t max_exact_pairs, std::int64_t sample_pairs) {
  MedianEstimate out;
  const std::int64_t all = n < 2 ? 0 : n * (n - 1) / 2;
  if (all <= max_exact_pairs || sample_pairs < 2) {
    out.median = out.low = out.high = exact_median_similarity(poses, n, threads);
    out.pairs = all;
    return out;
  }
  std::vector<float> values(static_cast<std::size_t>(sample_pairs));
  parallel_blocks(sample_pairs, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t p = begin; p < end; ++p) {
      const std::uint64_t h = mix(static_cast<std::uint64_t>(p) * 2 + 1);
      const std::uint64_t h2 = mix(static_cast<std::uint64_t>(p) * 2 + 2);
      const auto i = static_cast<std::int64_t>(h % static_cast<std::uint64_t>(n));
      auto j = static_cast<std::int64_t>(h2 % static_cast<std::uint64_t>(n - 1));
      if (j >= i) ++j;
      values[p] = pose_similarity(poses + i * kPoseFloats, poses + j * kPoseFloats);
    }
  });
  out.exact = false;
  out.pairs = sample_pairs;
  out.median = middle_of(values);
  // Ranks m/2 -+ 3.29 sqrt(m)/2 of the sample bracket the median of all pairs with 99.9 %.
  const double half_width = 3.29 * std::sqrt(static_cast<double>(sample_pairs)) / 2;
  const auto rank = [&](double r) {
    const auto q =
        static_cast<std::ptrdiff_t>(std::clamp(r, 0.0, static_cast<double>(sample_pairs - 1)));
    std::nth_element(values.begin(), values.begin() + q, values.end());
    return static_cast<double>(values[q]);
  };
  out.low = rank(static_cast<double>(sample_pairs) / 2 - half_width);
  out.high = rank(static_cast<double>(sample_pairs) / 2 + half_width);
  return out;
}

}  // namespace posetree
