// A hierarchy of exemplars: AP applied again to the exemplars until the top level fits a browsable
// tree, with a small quartet tree over every group (issue 14, item 1).
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/core/unrooted_tree.h"
#include "posetree/tree/quartet_maxcut.h"
#include "posetree/tree/quartets.h"

namespace posetree {

// The top level's cap when none is given (README, "Hierarchy": why 2,000).
constexpr std::int64_t kDefaultMaxLeaves = 2000;

// Where the build stands: `done` of `total` units of a step of one level.
struct HierarchyProgress {
  int level = 0;          // the level being made (1 = the first above the given exemplars)
  std::string_view step;  // "ap" (iterations), "groups" (group trees), or the top tree's steps
  std::int64_t done = 0;
  std::int64_t total = 0;
  double share = -1;  // as TreeProgress::share
};

using HierarchyProgressCallback = std::function<void(const HierarchyProgress&)>;

struct HierarchyOptions {
  std::int64_t max_leaves = kDefaultMaxLeaves;  // the top level holds at most this many
  double delta = 0.2;    // the first preference factor of each level (delta * median)
  int max_attempts = 6;  // passes on one level (delta doubled each) before giving up
  int sparse = 0;        // 0: dense AP where it fits, sparse over 64 neighbours beyond; else K
  int threads = 2;
  QuartetOptions quartets;  // for every group's tree and the top tree (progress is ignored)
  MaxCutOptions maxcut;     // likewise
  HierarchyProgressCallback progress;  // called from the calling thread when set
};

// Members of one upper-level exemplar and their tree.
struct HierarchyGroup {
  std::int64_t owner = 0;             // frame index of the upper-level exemplar
  std::vector<std::int64_t> members;  // sorted frame indices of the level below; owner among them
  UnrootedTree tree;                  // leaf i is members[i]; no edges for a single member
};

// One level of exemplars, and how it was made from the level below.
struct HierarchyLevel {
  std::vector<std::int64_t> exemplars;  // sorted frame indices
  // Below the top: the frame index of exemplars[i]'s owner one level up.
  std::vector<std::int64_t> parents;
  // Level 1 and up: groups[j] holds the members of the level below that exemplars[j] owns.
  std::vector<HierarchyGroup> groups;
  double delta = 0;       // the preference factor that made this level (0 for level 0)
  double preference = 0;  // the preference AP used
  int iterations = 0;
  bool converged = false;
  int attempts = 0;  // AP passes tried on the level below (more than 1: delta was raised)
  bool sparse = false;
  double seconds = 0;  // AP's passes and the group trees
};

struct Hierarchy {
  std::vector<HierarchyLevel> levels;  // [0]: the given exemplars; back(): the top
  UnrootedTree top_tree;               // over levels.back().exemplars (leaf i: exemplar i)
  double top_tree_seconds = 0;
};

// Checks the options; errors name the field ("max_leaves must be at least 2, got 1").
Status validate_hierarchy_options(const HierarchyOptions& options);

// The tree over `exemplars` (frame indices into n x 48 `poses`): pose quartets, then wQMC, as
// `posetree-build tree` makes it; for 2 or 3 exemplars the only tree, for 1 none.
UnrootedTree exemplar_tree(const float* poses, const std::vector<std::int64_t>& exemplars,
                           const QuartetOptions& quartets, const MaxCutOptions& maxcut);

// Clusters the exemplars' poses again by AP while a level has more than max_leaves, then builds
// every group's tree and the top tree. With at most max_leaves exemplars: one level, the tree of
// today. Deterministic for the options' seeds; errors name the level and the field at fault.
Result<Hierarchy> build_hierarchy(const float* poses, std::int64_t frames,
                                  const std::vector<std::int64_t>& exemplars,
                                  const HierarchyOptions& options);

}  // namespace posetree
