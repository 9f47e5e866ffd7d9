// Exact nearest poses under the abstraction stage's distance, d(a, b) = -pose_similarity(a, b) =
// max over the 16 joints of the joint's Euclidean distance: a vantage-point tree.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace posetree {

// d is a metric (a maximum of metrics), so a vantage-point tree (Yianilos 1993) prunes with the
// triangle inequality and stays exact: every node keeps, per child, the least and greatest
// distance of its points to the node's vantage point, and a child is skipped only when that range
// proves all its points farther than the current k-th neighbour (by more than a float rounding
// slack). Queries give the same neighbours as a brute-force scan ordered by (distance, index).
class PoseVpTree {
 public:
  // Indexes poses[0, n) (n x 48 floats, which must outlive the tree). Deterministic.
  PoseVpTree(const float* poses, std::int64_t n);

  // The k nearest indexed poses to `query` (48 floats) as (distance, index), nearest first, ties
  // by lower index; `skip` (an index, or -1) is left out, as a point is from its own neighbours.
  // The poses [seed_begin, seed_end) are tried first: likely neighbours (for a frame, the frames
  // around it in its clip) make the k-th distance small early and the search prune sooner. They
  // change the time only, never the answer.
  std::vector<std::pair<float, std::int64_t>> nearest(const float* query, int k,
                                                      std::int64_t skip = -1,
                                                      std::int64_t seed_begin = 0,
                                                      std::int64_t seed_end = 0) const;

  std::int64_t size() const { return n_; }

 private:
  struct Node {
    std::int64_t vantage = -1;        // a pose index; -1 for a leaf
    std::int64_t begin = 0, end = 0;  // a leaf's poses: order_[begin, end)
    int child[2] = {-1, -1};
    float lo[2] = {0, 0}, hi[2] = {0, 0};  // per child, its distances to the vantage point
  };
  int build(std::int64_t begin, std::int64_t end, std::uint64_t& rng,
            std::vector<std::pair<float, std::int64_t>>& scratch);
  struct Query;
  void offer(const Query& q, std::int64_t p) const;
  void search(int node, const Query& q) const;

  const float* poses_;
  std::int64_t n_;
  std::vector<std::int64_t> order_;
  std::vector<Node> nodes_;
  int root_ = -1;
};

}  // namespace posetree
