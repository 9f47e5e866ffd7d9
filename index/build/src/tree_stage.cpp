#include "tree_stage.h"

#include <optional>

#include "posetree/tree/quartet_maxcut.h"
#include "posetree/tree/tree_progress.h"
#include "stage_cache.h"

namespace posetree::build_detail {

Result<UnrootedTree> tree_stage(const IndexContents& c, const BuildOptions& a,
                                const std::string& dir,
                                std::map<std::string, std::string>& cache_log) {
  const std::vector<float> poses = exemplar_poses(c);
  const std::string parameters = "tree K=" + std::to_string(a.neighbours) +
                                 " R=" + std::to_string(a.ratio) + " d=" + std::to_string(a.decay) +
                                 " q=" + std::to_string(a.max_quartets) +
                                 " s=" + std::to_string(a.seed);
  const std::string path =
      dir + "/tree-" + key(parameters, poses.data(), poses.size() * 4) + ".npy";
  const auto k = static_cast<int>(c.exemplars.size());
  std::optional<UnrootedTree> hit;
  if (cache_entry_intact(path)) hit = read_cached_tree(path, k);
  if (hit) {
    cache_log["tree"] = "cached";
    return std::move(*hit);
  }
  std::vector<const float*> ex;
  for (std::int64_t f : c.exemplars) ex.push_back(&c.poses[f * kPoseFloats]);
  QuartetOptions qo = quartet_options(a);
  MaxCutOptions mo;
  mo.seed = a.seed;
  TreeProgressPrinter printer([&a](const std::string& line) { say(a, "%s", line.c_str()); });
  if (a.progress) qo.progress = mo.progress = printer.callback();
  UnrootedTree tree = quartet_maxcut_tree(k, pose_quartets(ex, qo, nullptr), mo);
  if (Status s = write_cached_tree(path, tree); !s) return s.error();
  if (Status s = seal_cache_entry(path); !s) return s.error();
  cache_log["tree"] = "computed";
  return tree;
}

}  // namespace posetree::build_detail
