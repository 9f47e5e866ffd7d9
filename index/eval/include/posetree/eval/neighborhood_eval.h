// How well a visual space (tree or scatter) keeps a reference's neighbours: the seed's Formula 7.
#pragma once

#include <vector>

#include "posetree/core/unrooted_tree.h"

namespace posetree {

// r(p, q) = #{v != p : d(p, v) < d(p, q)} for an n x n distance matrix (row-major).
std::vector<int> rank_distances(const std::vector<double>& distances, int n);

// Average deviation D of space a from reference g at neighbourhood size s (Formula 7).
double average_deviation(const std::vector<int>& rank_g, const std::vector<int>& rank_a, int n,
                         int s);

// Leaf-to-leaf edge counts of a tree as doubles, for rank_distances.
std::vector<double> tree_distances(const UnrootedTree& tree);

// Euclidean distances between the rows of points (n x dim).
std::vector<double> euclidean_distances(const std::vector<float>& points, int dim);

// The points (n x dim) projected on their two principal components (n x 2).
std::vector<float> pca_2d(const std::vector<float>& points, int dim);

}  // namespace posetree
