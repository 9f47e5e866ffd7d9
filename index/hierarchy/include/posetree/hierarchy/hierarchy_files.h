// A hierarchy as files: .npy arrays of each level and Newick trees, as `posetree-build hierarchy`
// writes them into its output folder.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/hierarchy/exemplar_hierarchy.h"

namespace posetree {

// Names and bytes, every level k from 0 (the given exemplars) to the top:
//   level-<k>-exemplars.npy  sorted int64 frame indices
//   level-<k>-parents.npy    below the top: int64, per exemplar its owner's frame one level up
//   level-<k>-groups.nwk     from level 1: line j is the tree of the members exemplar j owns
//                            (leaves: frames of level k - 1; "f;" for a single member)
//   top.nwk                  the top level's tree, as `posetree-build tree` writes it
std::vector<std::pair<std::string, std::string>> hierarchy_files(const Hierarchy& hierarchy);

// Writes them into `dir` (created if missing), all replaced as one set.
Status write_hierarchy_files(const Hierarchy& hierarchy, const std::string& dir);

}  // namespace posetree
