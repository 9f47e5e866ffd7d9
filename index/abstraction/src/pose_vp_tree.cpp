#include "posetree/abstraction/pose_vp_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/skeleton16.h"

namespace posetree {
namespace {

constexpr std::int64_t kLeafSize = 16;

float distance(const float* a, const float* b) {
  return -pose_similarity(a, b);
}

// Extremities first: they differ most, so a far pose is usually refused after a joint or two.
constexpr int kJointOrder[16] = {6, 9, 12, 15, 3, 5, 8, 11, 14, 2, 1, 4, 7, 10, 13, 0};

// distance(a, b) with the same float operations (so the same bits), or +inf as soon as one
// joint's squared distance exceeds `limit_sq`; the caller makes sure that then d > its bound.
float bounded_distance(const float* a, const float* b, float limit_sq) {
  float worst = 0;
  for (int v : kJointOrder) {
    const float dx = a[3 * v] - b[3 * v];
    const float dy = a[3 * v + 1] - b[3 * v + 1];
    const float dz = a[3 * v + 2] - b[3 * v + 2];
    const float sq = dx * dx + dy * dy + dz * dz;
    if (sq > limit_sq) return std::numeric_limits<float>::infinity();
    worst = std::max(worst, sq);
  }
  return std::sqrt(worst);
}

// The float distances may break the triangle inequality by a few units in the last place;
// a bound must exceed the k-th distance by more than this before a child is skipped.
double slack(double a, double b, double c) {
  return 1e-5 * (std::fabs(a) + std::fabs(b) + std::fabs(c)) + 1e-12;
}

std::uint64_t next_random(std::uint64_t& state) {  // splitmix64
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

PoseVpTree::PoseVpTree(const float* poses, std::int64_t n) : poses_(poses), n_(n) {
  order_.resize(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) order_[i] = i;
  std::uint64_t rng = 0x5eed;
  std::vector<std::pair<float, std::int64_t>> scratch;
  if (n > 0) root_ = build(0, n, rng, scratch);
}

int PoseVpTree::build(std::int64_t begin, std::int64_t end, std::uint64_t& rng,
                      std::vector<std::pair<float, std::int64_t>>& scratch) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (end - begin <= kLeafSize) {
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    return id;
  }
  // A random vantage point; the rest split at the median distance to it.
  std::swap(order_[begin],
            order_[begin + static_cast<std::int64_t>(next_random(rng) %
                                                     static_cast<std::uint64_t>(end - begin))]);
  const std::int64_t vantage = order_[begin];
  const float* v = poses_ + vantage * kPoseFloats;
  scratch.clear();
  for (std::int64_t p = begin + 1; p < end; ++p) {
    scratch.emplace_back(distance(v, poses_ + order_[p] * kPoseFloats), order_[p]);
  }
  const std::size_t half = scratch.size() / 2;
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(half),
                   scratch.end());
  Node node;
  node.vantage = vantage;
  const std::int64_t mid = begin + 1 + static_cast<std::int64_t>(half);
  for (int side = 0; side < 2; ++side) {
    const std::size_t from = side == 0 ? 0 : half, to = side == 0 ? half : scratch.size();
    node.lo[side] = std::numeric_limits<float>::infinity();
    node.hi[side] = 0;
    for (std::size_t q = from; q < to; ++q) {
      node.lo[side] = std::min(node.lo[side], scratch[q].first);
      node.hi[side] = std::max(node.hi[side], scratch[q].first);
      order_[begin + 1 + static_cast<std::int64_t>(q)] = scratch[q].second;
    }
  }
  const int inner = build(begin + 1, mid, rng, scratch);
  const int outer = build(mid, end, rng, scratch);
  node.child[0] = inner;
  node.child[1] = outer;
  nodes_[id] = node;
  return id;
}

struct PoseVpTree::Query {
  const float* pose;
  int k;
  std::int64_t skip, seed_begin, seed_end;
  std::vector<std::pair<float, std::int64_t>>* heap;  // a max-heap of the best k so far
};

std::vector<std::pair<float, std::int64_t>> PoseVpTree::nearest(const float* query, int k,
                                                                std::int64_t skip,
                                                                std::int64_t seed_begin,
                                                                std::int64_t seed_end) const {
  std::vector<std::pair<float, std::int64_t>> heap;
  if (k < 1 || root_ < 0) return heap;
  heap.reserve(static_cast<std::size_t>(k) + 1);
  seed_begin = std::clamp<std::int64_t>(seed_begin, 0, n_);
  seed_end = std::clamp<std::int64_t>(seed_end, seed_begin, n_);
  const Query q{query, k, skip, seed_begin, seed_end, &heap};
  for (std::int64_t p = seed_begin; p < seed_end; ++p) offer(q, p);
  search(root_, q);
  std::sort_heap(heap.begin(), heap.end());
  return heap;
}

void PoseVpTree::offer(const Query& q, std::int64_t p) const {
  if (p == q.skip) return;
  std::vector<std::pair<float, std::int64_t>>& heap = *q.heap;
  // Once k are held, a pose with one joint farther than the k-th distance (with room for
  // rounding: the bound is a little above tau^2) cannot enter.
  float limit_sq = std::numeric_limits<float>::infinity();
  const auto k = static_cast<std::size_t>(q.k);
  if (heap.size() == k) {
    const double tau = heap.front().first;
    limit_sq = static_cast<float>(tau * tau * (1 + 1e-5) + 1e-30);
  }
  const std::pair<float, std::int64_t> c{
      bounded_distance(q.pose, poses_ + p * kPoseFloats, limit_sq), p};
  if (heap.size() < k) {
    heap.push_back(c);
    std::push_heap(heap.begin(), heap.end());
  } else if (c < heap.front()) {
    std::pop_heap(heap.begin(), heap.end());
    heap.back() = c;
    std::push_heap(heap.begin(), heap.end());
  }
}

void PoseVpTree::search(int id, const Query& q) const {
  const Node& node = nodes_[id];
  const auto seeded = [&](std::int64_t p) { return p >= q.seed_begin && p < q.seed_end; };
  if (node.vantage < 0) {
    for (std::int64_t p = node.begin; p < node.end; ++p) {
      if (!seeded(order_[p])) offer(q, order_[p]);
    }
    return;
  }
  if (!seeded(node.vantage)) offer(q, node.vantage);
  const double d = distance(q.pose, poses_ + node.vantage * kPoseFloats);
  // The nearer side first: the one whose distance range d falls in or lies closer to.
  const auto gap = [&](int side) { return std::max({0.0, node.lo[side] - d, d - node.hi[side]}); };
  const int first = gap(0) <= gap(1) ? 0 : 1;
  const std::vector<std::pair<float, std::int64_t>>& heap = *q.heap;
  for (int side : {first, 1 - first}) {
    if (node.child[side] < 0) continue;
    if (heap.size() == static_cast<std::size_t>(q.k)) {
      const double tau = heap.front().first;
      if (gap(side) > tau + slack(d, node.hi[side], tau)) continue;
    }
    search(node.child[side], q);
  }
}

}  // namespace posetree
