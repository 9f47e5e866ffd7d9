#include "hierarchy_stage.h"

#include <algorithm>

#include "posetree/core/atomic_file.h"
#include "posetree/hierarchy/exemplar_hierarchy.h"
#include "posetree/tree/tree_progress.h"
#include "stage_cache.h"

namespace posetree::build_detail {
namespace {

HierarchyOptions hierarchy_options(const BuildOptions& a) {
  HierarchyOptions o;
  o.max_leaves = a.max_leaves;
  o.delta = a.delta;
  o.threads = 2;
  o.quartets = quartet_options(a);
  o.maxcut.seed = a.seed;
  return o;
}

// The hierarchy library's levels as the index stores them: owners by index, not by frame.
Result<std::vector<IndexLevel>> index_levels(const Hierarchy& h) {
  std::vector<IndexLevel> levels;
  for (std::size_t k = 1; k < h.levels.size(); ++k) {
    const HierarchyLevel& below = h.levels[k - 1];
    const HierarchyLevel& level = h.levels[k];
    if (level.groups.size() != level.exemplars.size() ||
        below.parents.size() != below.exemplars.size())
      return Error{"hierarchy: level " + std::to_string(k) + " is not whole"};
    IndexLevel out;
    out.exemplars = level.exemplars;
    out.below_owner.reserve(below.parents.size());
    for (std::int64_t owner : below.parents) {
      const auto at = std::lower_bound(level.exemplars.begin(), level.exemplars.end(), owner);
      if (at == level.exemplars.end() || *at != owner)
        return Error{"hierarchy: level " + std::to_string(k - 1) + " names an owner not on level " +
                     std::to_string(k)};
      out.below_owner.push_back(static_cast<std::int32_t>(at - level.exemplars.begin()));
    }
    for (std::size_t j = 0; j < level.groups.size(); ++j) {
      if (level.groups[j].owner != level.exemplars[j])
        return Error{"hierarchy: level " + std::to_string(k) + "'s groups are out of order"};
      out.group_trees.push_back(level.groups[j].tree);
    }
    levels.push_back(std::move(out));
  }
  return levels;
}

// A cached hierarchy: its levels (the index section's bytes) and the top tree's edges, trusted
// only when both read back as a valid hierarchy over these exemplars.
bool read_cached(const std::string& levels_path, const std::string& top_path, IndexContents& c) {
  if (!cache_entry_intact(levels_path) || !cache_entry_intact(top_path)) return false;
  // The section's bytes are O(exemplars): 1 GiB bounds any index this builder can write.
  Result<std::string> bytes = read_binary_file(levels_path, std::size_t{1} << 30);
  if (!bytes) return false;
  Result<std::vector<HierarchyLevelView>> views = view_hierarchy(
      bytes.value(), c.exemplars.data(), static_cast<std::int64_t>(c.exemplars.size()));
  if (!views) return false;
  std::optional<UnrootedTree> top =
      read_cached_tree(top_path, static_cast<int>(views.value().back().count));
  if (!top) return false;
  c.levels.clear();
  for (const HierarchyLevelView& v : views.value()) {
    IndexLevel level;
    level.exemplars.assign(v.exemplars, v.exemplars + v.count);
    level.below_owner.assign(v.below_owner, v.below_owner + v.below_count);
    for (std::int64_t j = 0; j < v.count; ++j) level.group_trees.push_back(v.group_tree(j));
    c.levels.push_back(std::move(level));
  }
  c.tree = std::move(*top);
  return true;
}

}  // namespace

Status hierarchy_stage(IndexContents& c, const BuildOptions& a, const std::string& dir,
                       std::map<std::string, std::string>& cache_log) {
  const std::vector<float> poses = exemplar_poses(c);
  const std::string parameters =
      "hierarchy L=" + std::to_string(a.max_leaves) + " delta=" + std::to_string(a.delta) +
      " K=" + std::to_string(a.neighbours) + " R=" + std::to_string(a.ratio) +
      " d=" + std::to_string(a.decay) + " q=" + std::to_string(a.max_quartets) +
      " s=" + std::to_string(a.seed);
  const std::string stem = dir + "/hierarchy-" + key(parameters, poses.data(), poses.size() * 4);
  if (read_cached(stem + ".levels", stem + "-top.npy", c)) {
    cache_log["hierarchy"] = "cached";
    return Ok{};
  }
  HierarchyOptions o = hierarchy_options(a);
  TreeProgressPrinter printer([&a](const std::string& line) { say(a, "%s", line.c_str()); });
  std::string step;
  if (a.progress) {
    o.progress = [&](const HierarchyProgress& p) {
      step = "hierarchy level " + std::to_string(p.level) + ": " + std::string(p.step);
      printer(TreeProgress{step, p.done, p.total, p.share});
    };
  }
  const auto frames = static_cast<std::int64_t>(c.poses.size() / kPoseFloats);
  Result<Hierarchy> h = build_hierarchy(c.poses.data(), frames, c.exemplars, o);
  if (!h) return Error{"hierarchy: " + h.error().message};
  for (const HierarchyLevel& l : h.value().levels) {
    say(a, "  level: %zu exemplars%s\n", l.exemplars.size(),
        l.attempts > 1 ? (" (delta raised to " + std::to_string(l.delta) + ")").c_str() : "");
  }
  Result<std::vector<IndexLevel>> levels = index_levels(h.value());
  if (!levels) return levels.error();
  // Known now, before the encoder's work: every tree's leaf edge counts must fit 16 bits.
  for (std::size_t k = 0; k < levels.value().size(); ++k) {
    for (const UnrootedTree& t : levels.value()[k].group_trees) {
      if (Status s = check_exemplar_count(t.leaf_count); !s)
        return Error{"hierarchy: a group of level " + std::to_string(k + 1) + ": " +
                     s.error().message};
    }
  }
  c.levels = std::move(levels.value());
  c.tree = std::move(h.value().top_tree);
  if (Status s = write_file_atomically(stem + ".levels", encode_hierarchy(c.levels)); !s) return s;
  if (Status s = write_cached_tree(stem + "-top.npy", c.tree); !s) return s;
  if (Status s = seal_cache_entry(stem + ".levels"); !s) return s;
  if (Status s = seal_cache_entry(stem + "-top.npy"); !s) return s;
  cache_log["hierarchy"] = "computed";
  return Ok{};
}

}  // namespace posetree::build_detail
