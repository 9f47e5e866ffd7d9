#include "posetree/quartets.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <thread>

namespace posetree {
namespace {

struct Pair {
  std::int32_t a, b;
  float d;      // distance of a and b
  float decay;  // lambda ^ O_ab
};

std::vector<float> distance_matrix(const std::vector<float>& x, int dim, int n, int threads) {
  std::vector<float> d(static_cast<std::size_t>(n) * n);
  auto rows = [&](int t) {
    for (int i = t; i < n; i += threads) {
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int k = 0; k < dim; ++k) {
          const double v = x[static_cast<std::size_t>(i) * dim + k] - x[static_cast<std::size_t>(j) * dim + k];
          s += v * v;
        }
        d[static_cast<std::size_t>(i) * n + j] = static_cast<float>(std::sqrt(s));
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(rows, t);
  rows(0);
  for (std::thread& th : pool) th.join();
  return d;
}

// SplitMix64: a seeded, order-free coin for sampling quartets uniformly and reproducibly.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t quartet_hash(const Quartet& q, std::uint64_t seed) {
  std::uint64_t h = mix(seed);
  for (std::int32_t v : {q.a, q.b, q.c, q.d}) h = mix(h ^ static_cast<std::uint32_t>(v));
  return h;
}

// Calls emit(quartet) for every reliable quartet whose first pair has index in [begin, end).
template <class Emit>
void scan_pairs(const std::vector<Pair>& pairs, const std::vector<float>& d, int n, double ratio,
                bool weighted, std::size_t begin, std::size_t end, Emit&& emit) {
  const auto dist = [&](std::int32_t i, std::int32_t j) {
    return d[static_cast<std::size_t>(i) * n + j];
  };
  for (std::size_t p = begin; p < end; ++p) {
    const Pair& x = pairs[p];
    for (std::size_t q = p + 1; q < pairs.size(); ++q) {
      const Pair& y = pairs[q];
      if (y.a == x.a || y.a == x.b || y.b == x.a || y.b == x.b) continue;
      const float inner = std::max(x.d, y.d);
      // The bridge is the smallest cross distance; it must exceed R times both inner ones.
      const float bridge =
          std::min(std::min(dist(x.a, y.a), dist(x.a, y.b)), std::min(dist(x.b, y.a), dist(x.b, y.b)));
      if (!(bridge > ratio * inner)) continue;
      float w = 1;
      if (weighted) w = (1 - x.d / bridge) * x.decay + (1 - y.d / bridge) * y.decay;
      Quartet qt = x.a < y.a ? Quartet{x.a, x.b, y.a, y.b, w} : Quartet{y.a, y.b, x.a, x.b, w};
      emit(qt);
    }
  }
}

}  // namespace

std::vector<Quartet> quartets_for_features(const std::vector<float>& features, int dim,
                                           const QuartetOptions& options, QuartetStats* stats) {
  const int n = static_cast<int>(features.size() / dim);
  QuartetStats local;
  QuartetStats& st = stats ? *stats : local;
  st = QuartetStats{};
  if (n < 4) return {};
  const int threads = std::max(1, options.threads);
  const std::vector<float> d = distance_matrix(features, dim, n, threads);
  const int k = std::min(options.neighbours, n - 1);
  // rank[j * n + i]: position (1..K) of i in j's neighbour list, K + 1 when absent.
  std::vector<std::uint16_t> rank(static_cast<std::size_t>(n) * n, static_cast<std::uint16_t>(k + 1));
  std::vector<Pair> pairs;
  std::vector<std::int32_t> order(n);
  for (int j = 0; j < n; ++j) {
    std::iota(order.begin(), order.end(), 0);
    const float* row = &d[static_cast<std::size_t>(j) * n];
    std::partial_sort(order.begin(), order.begin() + k + 1, order.end(), [&](int a, int b) {
      return row[a] != row[b] ? row[a] < row[b] : a < b;
    });
    int r = 0;
    for (int i = 0; i < k + 1 && r < k; ++i) {
      if (order[i] == j) continue;
      rank[static_cast<std::size_t>(j) * n + order[i]] = static_cast<std::uint16_t>(++r);
      pairs.push_back({std::min(j, order[i]), std::max(j, order[i]), row[order[i]], 0});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  pairs.erase(std::unique(pairs.begin(), pairs.end(),
                          [](const Pair& x, const Pair& y) { return x.a == y.a && x.b == y.b; }),
              pairs.end());
  for (Pair& p : pairs) {
    const double o = 0.5 * (rank[static_cast<std::size_t>(p.b) * n + p.a] +
                            rank[static_cast<std::size_t>(p.a) * n + p.b]);
    p.decay = static_cast<float>(std::pow(options.decay, o));
  }
  st.candidate_pairs = static_cast<std::int64_t>(pairs.size());

  // Pairs are split into interleaved blocks so both threads get early (long) rows.
  const std::size_t block = 64;
  const std::size_t blocks = (pairs.size() + block - 1) / block;
  std::vector<std::int64_t> counts(blocks, 0);
  auto count_blocks = [&](int t) {
    for (std::size_t b = t; b < blocks; b += threads) {
      scan_pairs(pairs, d, n, options.ratio, options.weighted, b * block,
                 std::min(pairs.size(), (b + 1) * block), [&](const Quartet&) { ++counts[b]; });
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(count_blocks, t);
  count_blocks(0);
  for (std::thread& th : pool) th.join();
  pool.clear();
  st.reliable = std::accumulate(counts.begin(), counts.end(), std::int64_t{0});

  const bool sample = st.reliable > options.max_per_type;
  const double keep = sample ? static_cast<double>(options.max_per_type) / st.reliable : 1.0;
  const auto threshold = static_cast<std::uint64_t>(keep * 18446744073709551615.0);
  std::vector<std::vector<Quartet>> found(blocks);
  auto collect_blocks = [&](int t) {
    for (std::size_t b = t; b < blocks; b += threads) {
      if (!sample) found[b].reserve(static_cast<std::size_t>(counts[b]));
      scan_pairs(pairs, d, n, options.ratio, options.weighted, b * block,
                 std::min(pairs.size(), (b + 1) * block), [&](const Quartet& q) {
                   if (!sample || quartet_hash(q, options.seed) <= threshold) found[b].push_back(q);
                 });
    }
  };
  for (int t = 1; t < threads; ++t) pool.emplace_back(collect_blocks, t);
  collect_blocks(0);
  for (std::thread& th : pool) th.join();
  std::vector<Quartet> out;
  for (const std::vector<Quartet>& f : found) out.insert(out.end(), f.begin(), f.end());
  st.kept = static_cast<std::int64_t>(out.size());
  return out;
}

std::vector<Quartet> pose_quartets(const std::vector<const float*>& poses,
                                   const QuartetOptions& options,
                                   std::vector<QuartetStats>* per_type) {
  std::vector<Quartet> all;
  if (per_type) per_type->assign(kFeatureTypeCount, QuartetStats{});
  for (int t = 0; t < kFeatureTypeCount; ++t) {
    const auto type = static_cast<FeatureType>(t);
    QuartetOptions typed = options;
    typed.seed = options.seed + static_cast<std::uint64_t>(t);
    const std::vector<Quartet> q = quartets_for_features(
        features_of(poses, type), feature_dimension(type), typed, per_type ? &(*per_type)[t] : nullptr);
    all.insert(all.end(), q.begin(), q.end());
  }
  return all;
}

std::string format_quartets(const std::vector<Quartet>& quartets,
                            const std::vector<std::int64_t>& labels) {
  std::string out;
  out.reserve(quartets.size() * 32);
  char line[128];
  for (const Quartet& q : quartets) {
    std::snprintf(line, sizeof line, "%lld,%lld|%lld,%lld:%.6g\n", static_cast<long long>(labels[q.a]),
                  static_cast<long long>(labels[q.b]), static_cast<long long>(labels[q.c]),
                  static_cast<long long>(labels[q.d]), q.w);
    out += line;
  }
  return out;
}

}  // namespace posetree
