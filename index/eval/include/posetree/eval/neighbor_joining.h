// Neighbour joining (Saitou & Nei 1987): the baseline tree from a distance matrix.
#pragma once

#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

// The unrooted binary tree NJ builds from an n x n symmetric distance matrix (row-major).
UnrootedTree neighbor_joining_tree(const std::vector<double>& distances, int n);

}  // namespace posetree
