// The build's tree stage for a one-level library: quartets and wQMC over the exemplars, cached.
#pragma once

#include <map>
#include <string>

#include "posetree/build/build_index.h"
#include "posetree/core/unrooted_tree.h"
#include "posetree/format/index_contents.h"

namespace posetree::build_detail {

// The tree over c's exemplars, from the cache in `dir` when their poses and the tree's parameters
// are unchanged (a rerun after the encoder stage failed, or after a change of encoder options,
// repeats neither quartets nor wQMC). Stored as its edges, so the numbering is exactly kept.
Result<UnrootedTree> tree_stage(const IndexContents& c, const BuildOptions& a,
                                const std::string& dir,
                                std::map<std::string, std::string>& cache_log);

}  // namespace posetree::build_detail
