// MotionExplorer-style hierarchy (Bernard et al.): recursive 2-means on joint coordinates.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

// Splits the points (n x dim, row-major) by 2-means (k-means++ seeding, fixed seed) until single
// points remain; the rooted binary hierarchy is returned unrooted (its root suppressed).
UnrootedTree hierarchical_kmeans_tree(const std::vector<float>& points, int dim,
                                      std::uint64_t seed);

}  // namespace posetree
