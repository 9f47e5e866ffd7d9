// A 2-D drawing layout of an unrooted tree (Felsenstein's equal-angle algorithm).
#pragma once

#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

struct Point2 {
  double x = 0, y = 0;
};

// Positions of every node: each subtree gets a wedge of angle proportional to its leaves, edges
// have unit length, the layout is centred on the first inner node.
std::vector<Point2> equal_angle_layout(const UnrootedTree& tree);

// Positions for drawing pictures at the leaves: leaves evenly on the unit circle in depth-first
// order, inner nodes at their leaves' middle angle and at radius depth / (deepest leaf's depth).
std::vector<Point2> radial_leaf_layout(const UnrootedTree& tree);

}  // namespace posetree
