#include "posetree/tree/quartets.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>

namespace posetree {
namespace {

struct Pair {
  std::int32_t a, b;
  float d;      // distance of a and b
  float decay;  // lambda ^ O_ab
};

// Reports `done` of `total` for `step` when a callback is set.
void report(const TreeProgressCallback& progress, std::string_view step, std::int64_t done,
            std::int64_t total) {
  if (progress) progress(TreeProgress{step, done, total});
}

std::vector<float> distance_matrix(const std::vector<float>& x, int dim, int n, int threads,
                                   const TreeProgressCallback& progress) {
  std::vector<float> d(static_cast<std::size_t>(n) * n);
  std::atomic<std::int64_t> rows_done{0};
  auto rows = [&](int t) {
    for (int i = t; i < n; i += threads) {
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int k = 0; k < dim; ++k) {
          const double v =
              x[static_cast<std::size_t>(i) * dim + k] - x[static_cast<std::size_t>(j) * dim + k];
          s += v * v;
        }
        d[static_cast<std::size_t>(i) * n + j] = static_cast<float>(std::sqrt(s));
      }
      const std::int64_t done = ++rows_done;
      if (t == 0) report(progress, "distances", done, n);  // the calling thread reports
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(rows, t);
  rows(0);
  for (std::thread& th : pool) th.join();
  report(progress, "distances", n, n);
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

// Whether candidate pairs x and y (disjoint or not) form a reliable quartet xa,xb|ya,yb.
bool reliable_quartet(const Pair& x, const Pair& y, const std::vector<float>& d, int n,
                      double ratio, bool weighted, Quartet& out) {
  if (y.a == x.a || y.a == x.b || y.b == x.a || y.b == x.b) return false;
  const auto dist = [&](std::int32_t i, std::int32_t j) {
    return d[static_cast<std::size_t>(i) * n + j];
  };
  const float inner = std::max(x.d, y.d);
  // The bridge is the smallest cross distance; it must exceed R times both inner ones.
  const float bridge =
      std::min(std::min(dist(x.a, y.a), dist(x.a, y.b)), std::min(dist(x.b, y.a), dist(x.b, y.b)));
  if (!(bridge > ratio * inner)) return false;
  float w = 1;
  if (weighted) w = (1 - x.d / bridge) * x.decay + (1 - y.d / bridge) * y.decay;
  out = x.a < y.a ? Quartet{x.a, x.b, y.a, y.b, w} : Quartet{y.a, y.b, x.a, x.b, w};
  return true;
}

// Calls emit(quartet) for every reliable quartet whose first pair has index in [begin, end).
template <class Emit>
void scan_pairs(const std::vector<Pair>& pairs, const std::vector<float>& d, int n, double ratio,
                bool weighted, std::size_t begin, std::size_t end, Emit&& emit) {
  Quartet qt{};
  for (std::size_t p = begin; p < end; ++p) {
    for (std::size_t q = p + 1; q < pairs.size(); ++q) {
      if (reliable_quartet(pairs[p], pairs[q], d, n, ratio, weighted, qt)) emit(qt);
    }
  }
}

template <class Work>
void run_threads(int threads, Work&& work) {
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work, t);
  work(0);
  for (std::thread& th : pool) th.join();
}

// Every pair of pairs tested: exact counts, then a seeded hash keeps a uniform sample.
std::vector<Quartet> exhaustive_quartets(const std::vector<Pair>& pairs,
                                         const std::vector<float>& d, int n,
                                         const QuartetOptions& options, int threads,
                                         QuartetStats& st) {
  // Pairs are split into interleaved blocks so both threads get early (long) rows.
  const std::size_t block = 64;
  const std::size_t blocks = (pairs.size() + block - 1) / block;
  std::vector<std::int64_t> counts(blocks, 0);
  // Progress in pairs of pairs tested, over both passes; pair p is tested against those after it.
  const auto p_count = static_cast<std::int64_t>(pairs.size());
  const std::int64_t total = p_count * (p_count - 1);
  std::atomic<std::int64_t> tested{0};
  const auto block_done = [&](int t, std::size_t b) {
    const auto lo = static_cast<std::int64_t>(b * block);
    const std::int64_t hi = std::min<std::int64_t>(p_count, lo + static_cast<std::int64_t>(block));
    const std::int64_t done = tested += (hi - lo) * (2 * p_count - lo - hi - 1) / 2;
    if (t == 0) report(options.progress, "pairs of pairs", done, total);
  };
  run_threads(threads, [&](int t) {
    for (std::size_t b = t; b < blocks; b += threads) {
      scan_pairs(pairs, d, n, options.ratio, options.weighted, b * block,
                 std::min(pairs.size(), (b + 1) * block), [&](const Quartet&) { ++counts[b]; });
      block_done(t, b);
    }
  });
  st.reliable = std::accumulate(counts.begin(), counts.end(), std::int64_t{0});
  const bool sample = st.reliable > options.max_per_type;
  const double keep = sample ? static_cast<double>(options.max_per_type) / st.reliable : 1.0;
  const auto threshold = static_cast<std::uint64_t>(keep * 18446744073709551615.0);
  std::vector<std::vector<Quartet>> found(blocks);
  run_threads(threads, [&](int t) {
    for (std::size_t b = t; b < blocks; b += threads) {
      if (!sample) found[b].reserve(static_cast<std::size_t>(counts[b]));
      scan_pairs(pairs, d, n, options.ratio, options.weighted, b * block,
                 std::min(pairs.size(), (b + 1) * block), [&](const Quartet& q) {
                   if (!sample || quartet_hash(q, options.seed) <= threshold) found[b].push_back(q);
                 });
      block_done(t, b);
    }
  });
  report(options.progress, "pairs of pairs", total, total);
  std::vector<Quartet> out;
  for (const std::vector<Quartet>& f : found) out.insert(out.end(), f.begin(), f.end());
  return out;
}

// Pairs of pairs drawn uniformly (seeded chunks, so the result does not depend on the thread
// count) until max_per_type reliable quartets are found; the reliable count is estimated.
std::vector<Quartet> sampled_quartets(const std::vector<Pair>& pairs, const std::vector<float>& d,
                                      int n, const QuartetOptions& options, int threads,
                                      QuartetStats& st) {
  constexpr int kDrawsPerChunk = 1 << 15;
  constexpr int kChunksPerRound = 16;
  const auto target = static_cast<std::size_t>(options.max_per_type);
  const std::uint64_t p_count = pairs.size();
  std::vector<Quartet> out;
  std::int64_t draws = 0, accepted = 0;
  // Stop also when reliable quartets are too rare to fill the target in reasonable time.
  const std::int64_t max_draws = std::max<std::int64_t>(200 * options.max_per_type, 1 << 24);
  for (std::uint64_t round = 0; out.size() < target && draws < max_draws; ++round) {
    std::vector<std::vector<Quartet>> found(kChunksPerRound);
    std::vector<std::int64_t> valid(kChunksPerRound, 0);
    run_threads(threads, [&](int t) {
      for (int c = t; c < kChunksPerRound; c += threads) {
        std::mt19937_64 rng(mix(options.seed ^ mix(round * kChunksPerRound + c)));
        Quartet q{};
        for (int k = 0; k < kDrawsPerChunk; ++k) {
          const std::uint64_t x = rng() % p_count, y = rng() % p_count;
          if (x == y) continue;
          ++valid[c];
          if (reliable_quartet(pairs[x], pairs[y], d, n, options.ratio, options.weighted, q)) {
            found[c].push_back(q);
          }
        }
      }
    });
    for (int c = 0; c < kChunksPerRound; ++c) {
      draws += valid[c];
      accepted += static_cast<std::int64_t>(found[c].size());
      out.insert(out.end(), found[c].begin(), found[c].end());
    }
    report(options.progress, "sampling", std::min(out.size(), target),
           static_cast<std::int64_t>(target));
  }
  const double combos = 0.5 * static_cast<double>(p_count) * static_cast<double>(p_count - 1);
  st.reliable = draws > 0 ? static_cast<std::int64_t>(combos * accepted / draws) : 0;
  st.estimated = true;
  // A pair of pairs drawn twice is kept once.
  std::sort(out.begin(), out.end(), [](const Quartet& x, const Quartet& y) {
    return std::tie(x.a, x.b, x.c, x.d) < std::tie(y.a, y.b, y.c, y.d);
  });
  out.erase(std::unique(out.begin(), out.end(),
                        [](const Quartet& x, const Quartet& y) {
                          return x.a == y.a && x.b == y.b && x.c == y.c && x.d == y.d;
                        }),
            out.end());
  if (out.size() > target) {
    // Keep a seeded subset rather than the smallest taxa, which sorting put first.
    std::mt19937_64 rng(mix(options.seed + 7));
    std::shuffle(out.begin(), out.end(), rng);
    out.resize(target);
  }
  return out;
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
  const std::vector<float> d = distance_matrix(features, dim, n, threads, options.progress);
  const int k = std::min(options.neighbours, n - 1);
  // rank[j * n + i]: position (1..K) of i in j's neighbour list, K + 1 when absent.
  std::vector<std::uint16_t> rank(static_cast<std::size_t>(n) * n,
                                  static_cast<std::uint16_t>(k + 1));
  std::vector<Pair> pairs;
  std::vector<std::int32_t> order(n);
  for (int j = 0; j < n; ++j) {
    std::iota(order.begin(), order.end(), 0);
    const float* row = &d[static_cast<std::size_t>(j) * n];
    std::partial_sort(order.begin(), order.begin() + k + 1, order.end(),
                      [&](int a, int b) { return row[a] != row[b] ? row[a] < row[b] : a < b; });
    int r = 0;
    for (int i = 0; i < k + 1 && r < k; ++i) {
      if (order[i] == j) continue;
      rank[static_cast<std::size_t>(j) * n + order[i]] = static_cast<std::uint16_t>(++r);
      pairs.push_back({std::min(j, order[i]), std::max(j, order[i]), row[order[i]], 0});
    }
    report(options.progress, "neighbours", j + 1, n);
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& x, const Pair& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  pairs.erase(std::unique(pairs.begin(), pairs.end(),
                          [](const Pair& x, const Pair& y) { return x.a == y.a && x.b == y.b; }),
              pairs.end());
  for (Pair& p : pairs) {
    const double o = 0.5 * (rank[static_cast<std::size_t>(p.b) * n + p.a] +
                            rank[static_cast<std::size_t>(p.a) * n + p.b]);
    p.decay = static_cast<float>(std::pow(options.decay, o));
  }
  st.candidate_pairs = static_cast<std::int64_t>(pairs.size());
  const double combos =
      0.5 * static_cast<double>(pairs.size()) * static_cast<double>(pairs.size() - 1);
  std::vector<Quartet> out = combos <= static_cast<double>(options.exhaustive_limit)
                                 ? exhaustive_quartets(pairs, d, n, options, threads, st)
                                 : sampled_quartets(pairs, d, n, options, threads, st);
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
    std::string step;
    if (options.progress) {
      typed.progress = [&](const TreeProgress& p) {
        step.assign("quartets ").append(kFeatureTypeNames[t]).append(": ").append(p.step);
        options.progress(TreeProgress{step, p.done, p.total});
      };
    }
    const std::vector<Quartet> q =
        quartets_for_features(features_of(poses, type), feature_dimension(type), typed,
                              per_type ? &(*per_type)[t] : nullptr);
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
    std::snprintf(line, sizeof line, "%lld,%lld|%lld,%lld:%.6g\n",
                  static_cast<long long>(labels[q.a]), static_cast<long long>(labels[q.b]),
                  static_cast<long long>(labels[q.c]), static_cast<long long>(labels[q.d]), q.w);
    out += line;
  }
  return out;
}

}  // namespace posetree
