#include "hierarchy_stage.h"

#include <algorithm>
#include <fstream>
#include <iterator>

#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"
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
  o.quartets.neighbours = a.neighbours;
  o.quartets.ratio = a.ratio;
  o.quartets.decay = a.decay;
  o.quartets.max_per_type = a.max_quartets / kFeatureTypeCount;
  o.quartets.seed = a.seed;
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

std::string read_whole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A cached hierarchy: its levels (the index section's bytes) and the top tree's edges, trusted
// only when both read back as a valid hierarchy over these exemplars.
bool read_cached(const std::string& levels_path, const std::string& top_path, IndexContents& c) {
  const std::string bytes = read_whole(levels_path);
  if (bytes.empty()) return false;
  Result<std::vector<HierarchyLevelView>> views =
      view_hierarchy(bytes, c.exemplars.data(), static_cast<std::int64_t>(c.exemplars.size()));
  Result<NpyArray<std::int64_t>> edges = read_npy_i64(top_path);
  if (!views || !edges || edges.value().shape.size() != 2 || edges.value().shape[1] != 2)
    return false;
  UnrootedTree top;
  top.leaf_count = static_cast<int>(views.value().back().count);
  top.node_count = top.leaf_count == 2 ? 2 : 2 * top.leaf_count - 2;
  const std::vector<std::int64_t>& e = edges.value().data;
  for (std::size_t i = 0; i + 1 < e.size(); i += 2) {
    if (e[i] < 0 || e[i] >= top.node_count || e[i + 1] < 0 || e[i + 1] >= top.node_count)
      return false;
    top.edges.push_back({static_cast<int>(e[i]), static_cast<int>(e[i + 1])});
  }
  if (!validate_tree(top)) return false;
  c.levels.clear();
  for (const HierarchyLevelView& v : views.value()) {
    IndexLevel level;
    level.exemplars.assign(v.exemplars, v.exemplars + v.count);
    level.below_owner.assign(v.below_owner, v.below_owner + v.below_count);
    for (std::int64_t j = 0; j < v.count; ++j) level.group_trees.push_back(v.group_tree(j));
    c.levels.push_back(std::move(level));
  }
  c.tree = std::move(top);
  return true;
}

}  // namespace

Status hierarchy_stage(IndexContents& c, const BuildOptions& a, const std::string& dir,
                       std::map<std::string, std::string>& cache_log) {
  std::vector<float> exemplar_poses;
  exemplar_poses.reserve(c.exemplars.size() * kPoseFloats);
  for (std::int64_t f : c.exemplars)
    exemplar_poses.insert(exemplar_poses.end(), &c.poses[f * kPoseFloats],
                          &c.poses[f * kPoseFloats] + kPoseFloats);
  const std::string parameters =
      "hierarchy L=" + std::to_string(a.max_leaves) + " delta=" + std::to_string(a.delta) +
      " K=" + std::to_string(a.neighbours) + " R=" + std::to_string(a.ratio) +
      " d=" + std::to_string(a.decay) + " q=" + std::to_string(a.max_quartets) +
      " s=" + std::to_string(a.seed);
  const std::string stem =
      dir + "/hierarchy-" + key(parameters, exemplar_poses.data(), exemplar_poses.size() * 4);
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
  std::vector<std::int64_t> edges;
  for (const auto& e : c.tree.edges) edges.insert(edges.end(), {e[0], e[1]});
  const auto rows = static_cast<std::int64_t>(c.tree.edges.size());
  if (Status s = write_file_atomically(stem + ".levels", encode_hierarchy(c.levels)); !s) return s;
  if (Status s = write_npy_i64(stem + "-top.npy", {rows, 2}, edges.data()); !s) return s;
  cache_log["hierarchy"] = "computed";
  return Ok{};
}

}  // namespace posetree::build_detail
