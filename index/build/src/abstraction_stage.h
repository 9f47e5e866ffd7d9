// The build's abstraction stage: Affinity Propagation over every pose, dense or sparse, its labels
// cached like every stage.
#pragma once

#include <map>
#include <string>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/build/build_index.h"
#include "posetree/core/pose_set.h"

namespace posetree::build_detail {

// How AP runs on n poses: 0 for dense, else the K of sparse AP; an error when the options cannot
// be met (--dense beyond memory, several ranks without --sparse).
Result<int> ap_method(std::int64_t n, const BuildOptions& a);
std::string ap_method_name(int sparse_k);
// How the poses were normalized, for cache keys and metadata: "normalize=retarget rest=bind", ...
// (given --poses, the options say how that import was made; import's defaults are these).
std::string normalization_key(const BuildOptions& a);
// AP labels from the cache in `dir` when the poses and parameters are unchanged, else computed
// (and cached by rank 0). The key holds the AP method: dense and sparse (or two K) give different
// labellings.
Result<ApResult> abstraction_stage(const PoseSet& set, const BuildOptions& a, int sparse_k,
                                   const std::string& dir,
                                   std::map<std::string, std::string>& cache_log);

}  // namespace posetree::build_detail
