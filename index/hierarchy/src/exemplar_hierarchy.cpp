#include "posetree/hierarchy/exemplar_hierarchy.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <thread>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/process_stats.h"
#include "posetree/core/skeleton16.h"

namespace posetree {
namespace {

// A pass must keep at most a quarter of its level: groups then hold 4 members or more on average
// (a group of 2 or 3 has only the trivial tree, nothing to browse), and 10^5 exemplars reach a
// top of 2,000 in three levels (4^3 > 50): a person descends in two or three steps. It also
// bounds the levels by log4(exemplars / max_leaves).
constexpr double kMinShrink = 0.25;

int ap_sparse_k(std::int64_t n, const HierarchyOptions& o) {
  if (o.sparse > 0) return o.sparse;
  return automatic_sparse_k(n);  // as build_index chooses
}

std::vector<float> gather(const float* poses, const std::vector<std::int64_t>& frames) {
  std::vector<float> out;
  out.reserve(frames.size() * kPoseFloats);
  for (std::int64_t f : frames)
    out.insert(out.end(), poses + f * kPoseFloats, poses + (f + 1) * kPoseFloats);
  return out;
}

Result<ApResult> cluster(const std::vector<float>& level_poses, std::int64_t n, double delta,
                         int level, const HierarchyOptions& o, bool* sparse) {
  ApOptions ap;
  ap.delta = delta;
  ap.threads = o.threads;
  if (o.progress) {
    ap.progress = [&](const ApProgress& p) {
      o.progress(HierarchyProgress{level, "ap", p.iteration, ap.max_iter, -1});
    };
  }
  const int k = ap_sparse_k(n, o);
  *sparse = k > 0;
  const std::string source = "level " + std::to_string(level - 1) + " exemplars";
  if (k == 0) return abstract_poses(level_poses.data(), n, ap, source);
  return abstract_poses_sparse(level_poses.data(), n, k, ap, source);
}

// Clusters `below` into the next level, raising delta until the level shrinks to a quarter (or
// to max_leaves).
Result<HierarchyLevel> next_level(const float* poses, HierarchyLevel& below, int level,
                                  double& delta, const HierarchyOptions& o) {
  const std::vector<float> level_poses = gather(poses, below.exemplars);
  const auto n = static_cast<std::int64_t>(below.exemplars.size());
  // A pass that reaches max_leaves is taken as it is: shrinking further would only thin the top.
  const auto wanted = std::max<std::int64_t>(
      {1, static_cast<std::int64_t>(std::floor(kMinShrink * static_cast<double>(n))),
       o.max_leaves});
  std::int64_t last = -1;
  // Why a larger delta: higher levels hold exemplars already spread apart, so under a small
  // delta * median most of them prefer themselves and the pass barely shrinks the level. How:
  // delta doubles (a preference twice as far below every similarity) until the pass quarters the
  // level, for at most max_attempts passes; then a clear error instead of a runaway.
  for (int attempt = 1; attempt <= o.max_attempts; ++attempt, delta *= 2) {
    HierarchyLevel up;
    Result<ApResult> r = cluster(level_poses, n, delta, level, o, &up.sparse);
    if (!r) return r.error();
    const ApResult& ap = r.value();
    last = static_cast<std::int64_t>(ap.exemplars.size());
    if (ap.exemplars.empty() ||
        std::any_of(ap.labels.begin(), ap.labels.end(), [](std::int64_t l) { return l < 0; })) {
      return Error{"level " + std::to_string(level) + ": AP on " + std::to_string(n) +
                   " exemplars found none at delta " + std::to_string(delta) +
                   " (no convergence); try another --delta"};
    }
    if (last > wanted) continue;
    up.delta = delta;
    up.preference = ap.preference;
    up.iterations = ap.iterations;
    up.converged = ap.converged;
    up.attempts = attempt;
    for (std::int64_t e : ap.exemplars) up.exemplars.push_back(below.exemplars[e]);
    below.parents.resize(below.exemplars.size());
    up.groups.resize(up.exemplars.size());
    for (std::size_t j = 0; j < up.exemplars.size(); ++j) up.groups[j].owner = up.exemplars[j];
    for (std::size_t i = 0; i < below.exemplars.size(); ++i) {
      const std::int64_t owner = below.exemplars[ap.labels[i]];
      below.parents[i] = owner;
      const auto j =
          std::lower_bound(up.exemplars.begin(), up.exemplars.end(), owner) - up.exemplars.begin();
      up.groups[j].members.push_back(below.exemplars[i]);
    }
    return up;
  }
  return Error{
      "level " + std::to_string(level) + ": AP on " + std::to_string(n) + " exemplars still left " +
      std::to_string(last) + " (more than a quarter and than max_leaves) after " +
      std::to_string(o.max_attempts) + " passes, the last at delta " + std::to_string(delta / 2) +
      "; the hierarchy cannot reach max_leaves = " + std::to_string(o.max_leaves)};
}

// Every group's tree, groups spread over the threads (each tree on one thread: the same tree at
// any thread count); progress from the calling thread, which works too.
void build_group_trees(const float* poses, std::vector<HierarchyGroup>& groups, int level,
                       const HierarchyOptions& o) {
  QuartetOptions qo = o.quartets;
  qo.threads = 1;
  qo.progress = nullptr;
  MaxCutOptions mo = o.maxcut;
  mo.progress = nullptr;
  const auto total = static_cast<std::int64_t>(groups.size());
  std::atomic<std::int64_t> next{0};
  std::atomic<std::int64_t> done{0};
  const auto work = [&](bool report) {
    for (std::int64_t g; (g = next.fetch_add(1)) < total;) {
      groups[g].tree = exemplar_tree(poses, groups[g].members, qo, mo);
      const std::int64_t d = done.fetch_add(1) + 1;
      if (report && o.progress) o.progress(HierarchyProgress{level, "groups", d, total, -1});
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < std::max(o.threads, 1); ++t) helpers.emplace_back(work, false);
  work(true);
  for (std::thread& t : helpers) t.join();
  if (o.progress) o.progress(HierarchyProgress{level, "groups", total, total, -1});
}

}  // namespace

Status validate_hierarchy_options(const HierarchyOptions& o) {
  if (o.max_leaves < 2)
    return Error{"max_leaves must be at least 2, got " + std::to_string(o.max_leaves)};
  if (!(o.delta > 0) || !std::isfinite(o.delta))
    return Error{"delta must be positive, got " + std::to_string(o.delta)};
  if (o.max_attempts < 1)
    return Error{"max_attempts must be at least 1, got " + std::to_string(o.max_attempts)};
  if (o.sparse < 0) return Error{"sparse must be 0 (automatic) or a K of at least 1"};
  if (o.threads < 1) return Error{"threads must be at least 1, got " + std::to_string(o.threads)};
  return Ok{};
}

UnrootedTree exemplar_tree(const float* poses, const std::vector<std::int64_t>& exemplars,
                           const QuartetOptions& quartets, const MaxCutOptions& maxcut) {
  const auto m = static_cast<int>(exemplars.size());
  if (m < 2) {
    UnrootedTree single;
    single.leaf_count = m;
    single.node_count = m;
    return single;
  }
  std::vector<const float*> ex;
  for (std::int64_t f : exemplars) ex.push_back(poses + f * kPoseFloats);
  std::vector<Quartet> q = m >= 4 ? pose_quartets(ex, quartets, nullptr) : std::vector<Quartet>{};
  return quartet_maxcut_tree(m, std::move(q), maxcut);
}

Result<Hierarchy> build_hierarchy(const float* poses, std::int64_t frames,
                                  const std::vector<std::int64_t>& exemplars,
                                  const HierarchyOptions& o) {
  if (Status s = validate_hierarchy_options(o); !s) return s.error();
  if (exemplars.empty()) return Error{"exemplars: none given"};
  for (std::size_t i = 0; i < exemplars.size(); ++i) {
    if (exemplars[i] < 0 || exemplars[i] >= frames || (i > 0 && exemplars[i] <= exemplars[i - 1]))
      return Error{"exemplars: entry " + std::to_string(i) + " (" + std::to_string(exemplars[i]) +
                   ") is not a sorted, distinct frame index below " + std::to_string(frames)};
  }
  Hierarchy h;
  h.levels.emplace_back();
  h.levels[0].exemplars = exemplars;
  // Each level starts from the delta the level below ended with: exemplars are sparser higher
  // up, so a level that needed a larger delta to shrink enough spares the next the failed passes.
  double delta = o.delta;
  while (static_cast<std::int64_t>(h.levels.back().exemplars.size()) > o.max_leaves) {
    const int level = static_cast<int>(h.levels.size());
    const Stopwatch clock;
    Result<HierarchyLevel> up = next_level(poses, h.levels.back(), level, delta, o);
    if (!up) return up.error();
    h.levels.push_back(std::move(up.value()));
    build_group_trees(poses, h.levels.back().groups, level, o);
    h.levels.back().seconds = clock.seconds();
  }
  const int top = static_cast<int>(h.levels.size()) - 1;
  QuartetOptions qo = o.quartets;
  MaxCutOptions mo = o.maxcut;
  if (o.progress) {
    qo.progress = mo.progress = [&](const TreeProgress& p) {
      o.progress(HierarchyProgress{top, p.step, p.done, p.total, p.share});
    };
  }
  const Stopwatch clock;
  h.top_tree = exemplar_tree(poses, h.levels.back().exemplars, qo, mo);
  h.top_tree_seconds = clock.seconds();
  return h;
}

}  // namespace posetree
