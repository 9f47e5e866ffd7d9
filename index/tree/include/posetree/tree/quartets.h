// Weighted quartets ab|cd from per-feature neighbourhoods (seed §3.2.2, DESIGN.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/tree/pose_features.h"
#include "posetree/tree/tree_progress.h"

namespace posetree {

// Topology ab|cd (taxa are indices 0..n-1) with its weight; a < b, c < d, a < c.
struct Quartet {
  std::int32_t a, b, c, d;
  float w;
};

struct QuartetOptions {
  int neighbours = 30;   // K
  double ratio = 1.2;    // R: reliable when the bridge exceeds R times both inner distances
  double decay = 0.95;   // lambda: weight falls with the pair's mutual neighbour rank
  bool weighted = true;  // false: every weight 1 (plain QMC)
  std::int64_t max_per_type = 1'000'000;  // a uniform, seeded sample when more are reliable
  // Up to this many pairs of candidate pairs every one is tested (exact counts); beyond, pairs
  // of pairs are drawn at random until max_per_type reliable ones are found (counts estimated).
  std::int64_t exhaustive_limit = 50'000'000;
  std::uint64_t seed = 1;
  int threads = 2;
  // When set: rows of distances and of neighbour lists, pairs of pairs tested (both passes) or
  // quartets sampled, each step named ("distances"; pose_quartets adds "quartets <type>: ").
  TreeProgressCallback progress;
};

struct QuartetStats {
  std::int64_t candidate_pairs = 0;
  std::int64_t reliable = 0;  // before sampling (an estimate when `estimated`)
  bool estimated = false;
  std::int64_t kept = 0;
};

// Quartets of n items described by `features` (n x dim, row-major) under Euclidean distance.
std::vector<Quartet> quartets_for_features(const std::vector<float>& features, int dim,
                                           const QuartetOptions& options, QuartetStats* stats);

// Quartets of every feature type of the given poses, merged into one set.
std::vector<Quartet> pose_quartets(const std::vector<const float*>& poses,
                                   const QuartetOptions& options,
                                   std::vector<QuartetStats>* per_type);

// Text, one "a,b|c,d:w" per line, taxa named by `labels` (e.g. exemplar frame indices).
std::string format_quartets(const std::vector<Quartet>& quartets,
                            const std::vector<std::int64_t>& labels);

}  // namespace posetree
