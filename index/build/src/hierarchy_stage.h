// The build's hierarchy stage: levels above the exemplars and the top tree, cached like AP.
#pragma once

#include <map>
#include <string>

#include "posetree/build/build_index.h"
#include "posetree/format/index_contents.h"

namespace posetree::build_detail {

// Fills c.levels and c.tree from c.poses and c.exemplars (more than a.max_leaves of them), from
// the cache in `dir` when the exemplars' poses and the parameters are unchanged.
Status hierarchy_stage(IndexContents& c, const BuildOptions& a, const std::string& dir,
                       std::map<std::string, std::string>& cache_log);

}  // namespace posetree::build_detail
