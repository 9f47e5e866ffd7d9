// Weighted Quartet Max-Cut (Snir & Rao 2010; Avni, Cohen & Snir 2015): quartets -> unrooted tree.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/unrooted_tree.h"
#include "posetree/tree/quartets.h"
#include "posetree/tree/tree_progress.h"

namespace posetree {

struct MaxCutOptions {
  std::uint64_t seed = 1;
  int sweeps = 40;      // coordinate-ascent sweeps of the rank-2 embedding per alpha
  int alpha_steps = 8;  // bisection steps on alpha
  // When set: cuts made of the n - 3 a tree over n taxa takes ("wqmc: cuts"), also called after
  // each alpha step so that the first cuts (the largest) show too.
  TreeProgressCallback progress;
};

// A tree over taxa 0..n-1 that satisfies much of the quartets' weight; deterministic for a seed.
UnrootedTree quartet_maxcut_tree(int n, std::vector<Quartet> quartets,
                                 const MaxCutOptions& options);

// The weighted share of `quartets` that `tree` displays (1 = all).
double satisfied_share(const UnrootedTree& tree, const std::vector<Quartet>& quartets);

}  // namespace posetree
