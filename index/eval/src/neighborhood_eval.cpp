#include "posetree/eval/neighborhood_eval.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include <Eigen/Eigenvalues>

namespace posetree {

std::vector<int> rank_distances(const std::vector<double>& d, int n) {
  std::vector<int> rank(static_cast<std::size_t>(n) * n, 0);
  std::vector<double> row;
  for (int p = 0; p < n; ++p) {
    row.clear();
    for (int v = 0; v < n; ++v) {
      if (v != p) row.push_back(d[static_cast<std::size_t>(p) * n + v]);
    }
    std::sort(row.begin(), row.end());
    for (int q = 0; q < n; ++q) {
      if (q == p) continue;
      const double x = d[static_cast<std::size_t>(p) * n + q];
      rank[static_cast<std::size_t>(p) * n + q] =
          static_cast<int>(std::lower_bound(row.begin(), row.end(), x) - row.begin());
    }
  }
  return rank;
}

double average_deviation(const std::vector<int>& rg, const std::vector<int>& ra, int n, int s) {
  double total = 0;
  for (int p = 0; p < n; ++p) {
    double sum_g = 0, sum_a = 0;
    int k_g = 0, k_a = 0;
    for (int q = 0; q < n; ++q) {
      if (q == p) continue;
      const std::size_t i = static_cast<std::size_t>(p) * n + q;
      const int dev = std::abs(rg[i] - ra[i]);
      if (rg[i] < s) sum_g += dev, ++k_g;
      if (ra[i] < s) sum_a += dev, ++k_a;
    }
    total += (k_g ? sum_g / k_g : 0) + (k_a ? sum_a / k_a : 0);
  }
  return total / (2.0 * n);
}

std::vector<double> tree_distances(const UnrootedTree& tree) {
  const std::vector<int> d = tree.leaf_distances();
  return std::vector<double>(d.begin(), d.end());
}

std::vector<double> euclidean_distances(const std::vector<float>& x, int dim) {
  const int n = static_cast<int>(x.size() / dim);
  std::vector<double> d(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      double s = 0;
      for (int k = 0; k < dim; ++k) {
        const double v =
            x[static_cast<std::size_t>(i) * dim + k] - x[static_cast<std::size_t>(j) * dim + k];
        s += v * v;
      }
      d[static_cast<std::size_t>(i) * n + j] = std::sqrt(s);
    }
  }
  return d;
}

std::vector<float> pca_2d(const std::vector<float>& x, int dim) {
  const int n = static_cast<int>(x.size() / dim);
  Eigen::MatrixXd m(n, dim);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < dim; ++k) m(i, k) = x[static_cast<std::size_t>(i) * dim + k];
  }
  m.rowwise() -= m.colwise().mean();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m.transpose() * m);
  // Eigenvalues come in increasing order: the last two columns are the main components.
  const Eigen::MatrixXd axes = eig.eigenvectors().rightCols(2).rowwise().reverse();
  const Eigen::MatrixXd projected = m * axes;
  std::vector<float> out(static_cast<std::size_t>(n) * 2);
  for (int i = 0; i < n; ++i) {
    out[2 * i] = static_cast<float>(projected(i, 0));
    out[2 * i + 1] = static_cast<float>(projected(i, 1));
  }
  return out;
}

}  // namespace posetree
