#include <catch2/catch.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/hierarchy/exemplar_hierarchy.h"
#include "posetree/hierarchy/hierarchy_files.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;

namespace {

// Real poses (two bundled CMU takes at 30 fps) and their AP exemplars at delta 0.2.
struct Library {
  std::vector<float> poses;
  std::int64_t frames = 0;
  std::vector<std::int64_t> exemplars;
};

const Library& library() {
  static const Library lib = [] {
    Library l;
    Result<ImportReport> report =
        import_motions({test::source_path("data/cmu/asf-amc/01/01_01.amc"),
                        test::source_path("data/cmu/asf-amc/01/01_02.amc")},
                       ImportOptions{});
    REQUIRE(report.ok());
    l.poses = report.value().poses.poses;
    l.frames = report.value().poses.frame_count();
    Result<ApResult> ap = abstract_poses(l.poses.data(), l.frames, ApOptions{});
    REQUIRE(ap.ok());
    l.exemplars = ap.value().exemplars;
    return l;
  }();
  return lib;
}

HierarchyOptions small_options(std::int64_t max_leaves) {
  HierarchyOptions o;
  o.max_leaves = max_leaves;
  o.quartets.max_per_type = 100'000;
  return o;
}

bool same_tree(const UnrootedTree& a, const UnrootedTree& b) {
  return a.leaf_count == b.leaf_count && a.node_count == b.node_count && a.edges == b.edges;
}

}  // namespace

TEST_CASE("a small cap forces levels, each a partition of the one below", "[hierarchy]") {
  const Library& lib = library();
  INFO(lib.frames << " frames, " << lib.exemplars.size() << " exemplars");
  REQUIRE(lib.exemplars.size() > 150);
  Result<Hierarchy> built =
      build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, small_options(50));
  REQUIRE(built.ok());
  const Hierarchy& h = built.value();
  REQUIRE(h.levels.size() >= 3);
  CHECK(h.levels[0].exemplars == lib.exemplars);
  CHECK(h.levels.back().exemplars.size() <= 50);
  CHECK(h.levels.back().parents.empty());
  for (std::size_t k = 1; k < h.levels.size(); ++k) {
    const HierarchyLevel& below = h.levels[k - 1];
    const HierarchyLevel& up = h.levels[k];
    INFO("level " << k);
    // Each pass keeps at most a quarter, or reaches the cap.
    CHECK((up.exemplars.size() * 4 <= below.exemplars.size() || up.exemplars.size() <= 50));
    CHECK(std::is_sorted(up.exemplars.begin(), up.exemplars.end()));
    REQUIRE(below.parents.size() == below.exemplars.size());
    REQUIRE(up.groups.size() == up.exemplars.size());
    std::multiset<std::int64_t> covered;
    for (std::size_t j = 0; j < up.groups.size(); ++j) {
      const HierarchyGroup& g = up.groups[j];
      CHECK(g.owner == up.exemplars[j]);
      // The owner is one of its own members, and every member's parent is the owner.
      CHECK(std::binary_search(g.members.begin(), g.members.end(), g.owner));
      CHECK(std::is_sorted(g.members.begin(), g.members.end()));
      for (std::int64_t m : g.members) {
        covered.insert(m);
        const auto i = std::lower_bound(below.exemplars.begin(), below.exemplars.end(), m) -
                       below.exemplars.begin();
        REQUIRE(i < static_cast<std::ptrdiff_t>(below.exemplars.size()));
        CHECK(below.exemplars[i] == m);
        CHECK(below.parents[i] == g.owner);
      }
      // Each group's tree has exactly its members as leaves.
      CHECK(g.tree.leaf_count == static_cast<int>(g.members.size()));
      if (g.members.size() >= 2) CHECK(validate_tree(g.tree).ok());
      if (g.members.size() == 1) CHECK(g.tree.edges.empty());
    }
    // Every exemplar of the level below in exactly one group.
    CHECK(covered == std::multiset<std::int64_t>(below.exemplars.begin(), below.exemplars.end()));
    for (std::int64_t p : below.parents)
      CHECK(std::binary_search(up.exemplars.begin(), up.exemplars.end(), p));
  }
  CHECK(h.top_tree.leaf_count == static_cast<int>(h.levels.back().exemplars.size()));
  CHECK(validate_tree(h.top_tree).ok());
}

TEST_CASE("a group's tree is the tree of its members alone", "[hierarchy]") {
  const Library& lib = library();
  const HierarchyOptions o = small_options(50);
  Result<Hierarchy> built = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  REQUIRE(built.ok());
  const HierarchyLevel& level1 = built.value().levels.at(1);
  const auto largest = std::max_element(level1.groups.begin(), level1.groups.end(),
                                        [](const HierarchyGroup& a, const HierarchyGroup& b) {
                                          return a.members.size() < b.members.size();
                                        });
  REQUIRE(largest->members.size() >= 4);
  CHECK(same_tree(largest->tree,
                  exemplar_tree(lib.poses.data(), largest->members, o.quartets, o.maxcut)));
}

TEST_CASE("under the cap, one level and today's tree", "[hierarchy]") {
  const Library& lib = library();
  // Sixty of the exemplars keep the direct tree fast.
  const std::vector<std::int64_t> some(lib.exemplars.begin(), lib.exemplars.begin() + 60);
  HierarchyOptions o;  // the tree command's defaults: K 30, R 1.2, 4M quartets, seed 1
  o.quartets.max_per_type = 4'000'000 / kFeatureTypeCount;
  Result<Hierarchy> built = build_hierarchy(lib.poses.data(), lib.frames, some, o);
  REQUIRE(built.ok());
  REQUIRE(built.value().levels.size() == 1);
  CHECK(built.value().levels[0].exemplars == some);
  CHECK(built.value().levels[0].parents.empty());
  std::vector<const float*> ex;
  for (std::int64_t f : some) ex.push_back(&lib.poses[f * kPoseFloats]);
  const UnrootedTree today = quartet_maxcut_tree(static_cast<int>(some.size()),
                                                 pose_quartets(ex, o.quartets, nullptr), o.maxcut);
  CHECK(same_tree(built.value().top_tree, today));
  CHECK(to_newick(built.value().top_tree, some) == to_newick(today, some));
}

TEST_CASE("the same options give the same hierarchy", "[hierarchy]") {
  const Library& lib = library();
  HierarchyOptions o = small_options(50);
  Result<Hierarchy> a = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  o.threads = 1;
  Result<Hierarchy> b = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  REQUIRE(a.value().levels.size() == b.value().levels.size());
  for (std::size_t k = 0; k < a.value().levels.size(); ++k) {
    CHECK(a.value().levels[k].exemplars == b.value().levels[k].exemplars);
    CHECK(a.value().levels[k].parents == b.value().levels[k].parents);
    for (std::size_t j = 0; j < a.value().levels[k].groups.size(); ++j)
      CHECK(same_tree(a.value().levels[k].groups[j].tree, b.value().levels[k].groups[j].tree));
  }
  CHECK(same_tree(a.value().top_tree, b.value().top_tree));
}

TEST_CASE("progress names the levels and counts every group", "[hierarchy]") {
  const Library& lib = library();
  HierarchyOptions o = small_options(50);
  std::map<int, std::int64_t> groups_total;
  std::map<int, std::int64_t> groups_last;
  o.progress = [&](const HierarchyProgress& p) {
    if (p.step == "groups") {
      groups_total[p.level] = p.total;
      groups_last[p.level] = p.done;
    }
  };
  Result<Hierarchy> built = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  REQUIRE(built.ok());
  const Hierarchy& h = built.value();
  for (std::size_t k = 1; k < h.levels.size(); ++k) {
    CHECK(groups_total[static_cast<int>(k)] ==
          static_cast<std::int64_t>(h.levels[k].groups.size()));
    CHECK(groups_last[static_cast<int>(k)] == groups_total[static_cast<int>(k)]);
  }
}

TEST_CASE("refusals name the field", "[hierarchy]") {
  const Library& lib = library();
  HierarchyOptions o;
  o.max_leaves = 1;
  Result<Hierarchy> r = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message == "max_leaves must be at least 2, got 1");
  o = HierarchyOptions{};
  std::vector<std::int64_t> unsorted = {5, 3};
  r = build_hierarchy(lib.poses.data(), lib.frames, unsorted, o);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message.find("exemplars: entry 1 (3)") == 0);
  // One pass allowed and a delta too small to shrink the level: a clear error, not a runaway.
  o.max_leaves = 2;
  o.delta = 1e-6;
  o.max_attempts = 1;
  r = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().message.find("level 1: AP on ") == 0);
  CHECK(r.error().message.find("cannot reach max_leaves = 2") != std::string::npos);
}

TEST_CASE("a delta too small to shrink a level is raised", "[hierarchy]") {
  const Library& lib = library();
  HierarchyOptions o = small_options(50);
  o.delta = 0.04;  // preference near 0: every exemplar of level 0 stays its own
  Result<Hierarchy> built = build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, o);
  INFO((built.ok() ? std::string() : built.error().message));
  REQUIRE(built.ok());
  const HierarchyLevel& level1 = built.value().levels.at(1);
  CHECK(level1.attempts > 1);
  CHECK(level1.delta == Approx(0.04 * (1 << (level1.attempts - 1))));
  CHECK(level1.exemplars.size() * 4 <= lib.exemplars.size());
  CHECK(built.value().levels.back().exemplars.size() <= 50);
}

TEST_CASE("the files hold every level's arrays and one Newick line per group", "[hierarchy]") {
  const Library& lib = library();
  Result<Hierarchy> built =
      build_hierarchy(lib.poses.data(), lib.frames, lib.exemplars, small_options(50));
  REQUIRE(built.ok());
  const Hierarchy& h = built.value();
  std::map<std::string, std::string> files;
  for (auto& [name, bytes] : hierarchy_files(h)) files[name] = bytes;
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const std::string prefix = "level-" + std::to_string(k) + "-";
    INFO(prefix);
    Result<NpyArray<std::int64_t>> ex = decode_npy_i64(files.at(prefix + "exemplars.npy"), "x");
    REQUIRE(ex.ok());
    CHECK(ex.value().data == h.levels[k].exemplars);
    CHECK(files.count(prefix + "parents.npy") == (k + 1 < h.levels.size() ? 1u : 0u));
    if (k + 1 < h.levels.size()) {
      Result<NpyArray<std::int64_t>> p = decode_npy_i64(files.at(prefix + "parents.npy"), "p");
      REQUIRE(p.ok());
      CHECK(p.value().data == h.levels[k].parents);
    }
    if (k == 0) continue;
    std::istringstream lines(files.at(prefix + "groups.nwk"));
    std::size_t j = 0;
    for (std::string line; std::getline(lines, line); ++j) {
      REQUIRE(j < h.levels[k].groups.size());
      const HierarchyGroup& g = h.levels[k].groups[j];
      if (g.members.size() == 1) {
        CHECK(line == std::to_string(g.members[0]) + ";");
        continue;
      }
      // parse_newick refuses a two-leaf tree (rooted, it unroots to 3 nodes): checked as text.
      if (g.members.size() == 2) {
        CHECK(line ==
              "(" + std::to_string(g.members[0]) + "," + std::to_string(g.members[1]) + ");");
        continue;
      }
      Result<LabelledTree> parsed = parse_newick(line, prefix + "groups.nwk");
      INFO(line << ": " << (parsed.ok() ? std::string() : parsed.error().message));
      REQUIRE(parsed.ok());
      std::vector<std::int64_t> labels = parsed.value().labels;
      std::sort(labels.begin(), labels.end());
      CHECK(labels == g.members);
    }
    CHECK(j == h.levels[k].groups.size());
  }
  CHECK(files.at("top.nwk") == to_newick(h.top_tree, h.levels.back().exemplars) + "\n");
}
