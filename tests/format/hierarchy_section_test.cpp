// Section hierarchy: its bytes round trip, and each way it can be wrong is refused by name.
#include <catch2/catch.hpp>

#include <cstring>

#include "posetree/format/hierarchy_section.h"
#include "posetree/format/index_contents.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

UnrootedTree tree_of(int leaves, std::vector<std::array<int, 2>> edges) {
  UnrootedTree t;
  t.leaf_count = leaves;
  t.node_count = leaves <= 2 ? leaves : 2 * leaves - 2;
  t.edges = std::move(edges);
  return t;
}

// Level 0: frames 0, 2, 4, 6, 8. Level 1: frame 2 owns the first three, frame 6 the last two.
// Level 2: frame 6 owns both.
const std::vector<std::int64_t> kLevel0 = {0, 2, 4, 6, 8};

std::vector<IndexLevel> two_levels() {
  IndexLevel one;
  one.exemplars = {2, 6};
  one.below_owner = {0, 0, 0, 1, 1};
  one.group_trees = {tree_of(3, {{0, 3}, {1, 3}, {2, 3}}), tree_of(2, {{0, 1}})};
  IndexLevel two;
  two.exemplars = {6};
  two.below_owner = {0, 0};
  two.group_trees = {tree_of(2, {{0, 1}})};
  return {one, two};
}

std::string refusal(const std::vector<IndexLevel>& levels) {
  const std::string bytes = encode_hierarchy(levels);
  Result<std::vector<HierarchyLevelView>> v = view_hierarchy(bytes, kLevel0.data(), 5);
  REQUIRE_FALSE(v.ok());
  return v.error().message;
}

}  // namespace

TEST_CASE("a hierarchy section round trips with each level's groups tabulated", "[index]") {
  const std::string bytes = encode_hierarchy(two_levels());
  Result<std::vector<HierarchyLevelView>> v = view_hierarchy(bytes, kLevel0.data(), 5);
  REQUIRE(v.ok());
  REQUIRE(v.value().size() == 2);
  const HierarchyLevelView& one = v.value()[0];
  CHECK(one.count == 2);
  CHECK(one.below_count == 5);
  CHECK(one.exemplars[1] == 6);
  CHECK(one.members == std::vector<std::int32_t>{0, 1, 2, 3, 4});
  CHECK(one.member_count(0) == 3);
  CHECK(one.member_count(1) == 2);
  CHECK(one.group_tree(0).edges == two_levels()[0].group_trees[0].edges);
  CHECK(one.group_tree(1).node_count == 2);
  CHECK(v.value()[1].member_count(0) == 2);
}

TEST_CASE("a hierarchy section that contradicts itself is refused, naming the level", "[index]") {
  std::vector<IndexLevel> owner = two_levels();
  owner[0].below_owner[3] = 2;
  CHECK_THAT(refusal(owner), Contains("level 1: owner of exemplar 3 below is out of range"));

  std::vector<IndexLevel> stranger = two_levels();
  stranger[0].exemplars = {2, 7};  // frame 7 is no exemplar of level 0
  stranger[1].exemplars = {7};
  CHECK_THAT(refusal(stranger), Contains("level 1: exemplar 1 (frame 7) is not among its own"));

  std::vector<IndexLevel> not_owner = two_levels();
  not_owner[0].below_owner = {0, 1, 1, 1, 0};  // frame 2 (member 1) is owned by frame 6
  not_owner[0].group_trees = {tree_of(2, {{0, 1}}), tree_of(3, {{0, 3}, {1, 3}, {2, 3}})};
  CHECK_THAT(refusal(not_owner), Contains("level 1: exemplar 0 (frame 2) is not among its own"));

  std::vector<IndexLevel> path = two_levels();
  path[0].group_trees[0] = tree_of(3, {{0, 1}, {1, 2}, {2, 3}});  // leaf 1 has degree 2
  CHECK_THAT(refusal(path), Contains("level 1: group 0: tree: node 1 has degree 2"));

  std::vector<IndexLevel> no_shrink = two_levels();
  no_shrink[1].exemplars = {2, 6};
  no_shrink[1].below_owner = {0, 1};
  no_shrink[1].group_trees = {tree_of(1, {}), tree_of(1, {})};
  CHECK_THAT(refusal(no_shrink), Contains("level 2: 2 exemplars over 2"));

  const std::string bytes = encode_hierarchy(two_levels());
  for (std::size_t cut : {std::size_t{10}, std::size_t{100}, bytes.size() - 8}) {
    Result<std::vector<HierarchyLevelView>> v =
        view_hierarchy(std::string_view(bytes).substr(0, cut), kLevel0.data(), 5);
    CHECK_FALSE(v.ok());
  }
  Result<std::vector<HierarchyLevelView>> other = view_hierarchy(bytes, kLevel0.data(), 4);
  REQUIRE_FALSE(other.ok());
  CHECK_THAT(other.error().message, Contains("the level below has 4"));
}

TEST_CASE("an index with levels is version 3, and its tree must be the top level's", "[index]") {
  IndexContents c;
  c.metadata_json = "{}";
  c.clips = {ClipRecord{"a", "a.bvh", 0, 10, 30}};
  c.poses.assign(10 * kPoseFloats, 0.5f);
  c.exemplars = kLevel0;
  c.frame_cluster = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4};
  c.levels = two_levels();
  c.tree = tree_of(2, {{0, 1}});
  // Two levels above, but the top (level 2) has one exemplar: its tree cannot be a 2-leaf tree.
  CHECK_THAT(encode_contents(c).error().message, Contains("top level's exemplars"));
  c.levels.pop_back();  // level 1 on top: two exemplars, one edge
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  REQUIRE(sections.ok());
  Result<std::string> bytes = encode_index(sections.value());
  REQUIRE(bytes.ok());
  Result<MappedIndex> mapped =
      MappedIndex::view(bytes.value().data(), bytes.value().size(), "levels.ptree", true);
  REQUIRE(mapped.ok());
  CHECK(mapped.value().version() == 3);
  Result<IndexView> view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  CHECK(view.value().levels().size() == 1);
  CHECK(view.value().tree().leaf_count == 2);

  // The same sections marked version 2: a hierarchy there is refused.
  Result<std::string> old = encode_index(sections.value(), 2);
  REQUIRE(old.ok());
  Result<MappedIndex> old_mapped =
      MappedIndex::view(old.value().data(), old.value().size(), "old.ptree", true);
  REQUIRE(old_mapped.ok());
  Result<IndexView> old_view = IndexView::from(old_mapped.value());
  REQUIRE_FALSE(old_view.ok());
  CHECK_THAT(old_view.error().message, Contains("hierarchy: present before version 3"));
}
