#include "posetree/hierarchy/hierarchy_files.h"

#include <filesystem>

#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"

namespace posetree {
namespace {

std::string tree_text(const UnrootedTree& tree, const std::vector<std::int64_t>& labels) {
  if (labels.empty()) return ";";
  if (labels.size() == 1) return std::to_string(labels[0]) + ";";
  return to_newick(tree, labels);
}

}  // namespace

std::vector<std::pair<std::string, std::string>> hierarchy_files(const Hierarchy& h) {
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const HierarchyLevel& level = h.levels[k];
    const std::string prefix = "level-" + std::to_string(k) + "-";
    const auto n = static_cast<std::int64_t>(level.exemplars.size());
    files.emplace_back(prefix + "exemplars.npy", encode_npy_i64({n}, level.exemplars.data()));
    if (!level.parents.empty())
      files.emplace_back(prefix + "parents.npy", encode_npy_i64({n}, level.parents.data()));
    if (k > 0) {
      std::string text;
      for (const HierarchyGroup& g : level.groups) text += tree_text(g.tree, g.members) + "\n";
      files.emplace_back(prefix + "groups.nwk", std::move(text));
    }
  }
  files.emplace_back("top.nwk", tree_text(h.top_tree, h.levels.back().exemplars) + "\n");
  return files;
}

Status write_hierarchy_files(const Hierarchy& h, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{dir + ": cannot create the output folder: " + ec.message()};
  const std::vector<std::pair<std::string, std::string>> files = hierarchy_files(h);
  std::vector<std::pair<std::string, std::string_view>> paths;
  for (const auto& [name, bytes] : files) paths.emplace_back(dir + "/" + name, bytes);
  return write_files_atomically(paths);
}

}  // namespace posetree
