// The levels above the frames' exemplars (section hierarchy): what a library too large for one
// browsable tree keeps, so that every exemplar of a level owns a small tree of the level below.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/core/unrooted_tree.h"

namespace posetree {

// One level above level 0 (the exemplars section), as the builder fills it.
struct IndexLevel {
  std::vector<std::int64_t> exemplars;  // sorted frame indices, each an exemplar of the level below
  std::vector<std::int32_t> below_owner;  // per exemplar of the level below, its owner here
  // Per exemplar here, the tree over its members (the level below's exemplars it owns, in frame
  // order: leaf i is the i-th); a single member's tree has one node and no edges.
  std::vector<UnrootedTree> group_trees;
};

// Section hierarchy, little-endian:
//   0 u32 level count T (levels 1..T) · 4 zeros · 8 u64 group edges E in all · 16 zeros to 64 ·
//   T x {u64 exemplars K_k, u64 exemplars of the level below K_(k-1)}, zero-padded to 64 ·
//   per level k = 1..T: K_k x i64 exemplar frames · K_(k-1) x i32 owners (padded to 8) ·
//   its groups' edges in exemplar order, {u32, u32} each (a group of m members has 0, 1 or
//   2m - 3 edges for m = 1, 2 or more)
std::string encode_hierarchy(const std::vector<IndexLevel>& levels);

// The section in a mapped file, with each level's groups tabulated at load.
struct HierarchyLevelView {
  std::int64_t count = 0;        // K_k
  std::int64_t below_count = 0;  // K_(k-1)
  const std::int64_t* exemplars = nullptr;
  const std::int32_t* below_owner = nullptr;
  const std::uint32_t* edges = nullptr;  // the groups' edges, 2 values each
  // Group j's members (indices on the level below, ascending) are
  // members[member_begin[j] .. member_begin[j + 1]); its edges start at edge 2 * edge_begin[j].
  std::vector<std::int32_t> members;
  std::vector<std::int64_t> member_begin;
  std::vector<std::int64_t> edge_begin;

  std::int64_t member_count(std::int64_t group) const {
    return member_begin[group + 1] - member_begin[group];
  }
  // Group j's tree (leaf i: its i-th member).
  UnrootedTree group_tree(std::int64_t group) const;
};

// Checks counts, sizes, that owners and exemplars agree level by level (each exemplar is a
// member of its own group, the members' frames are `level0` exemplars' on level 1 and the
// level below's otherwise), and that every group's tree is a valid tree over its members.
// `level0` holds the K_0 sorted frames of the exemplars section; the error says what is wrong
// (the caller names the section).
Result<std::vector<HierarchyLevelView>> view_hierarchy(std::string_view bytes,
                                                       const std::int64_t* level0,
                                                       std::int64_t level0_count);

// Edges of a group of `members` members' tree.
std::int64_t group_edge_count(std::int64_t members);

}  // namespace posetree
