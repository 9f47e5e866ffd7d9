// The build's encoder stage: the given model, or one trained on the library (its preset, epochs or
// budget, seed and rig noise), cached like AP.
#pragma once

#include <map>
#include <string>

#include "posetree/build/build_index.h"
#include "posetree/core/pose_set.h"
#include "posetree/encoder/model.h"

namespace posetree::build_detail {

// a.model read, or a model trained on `set`'s poses; from the cache in `dir` when the clips, the
// poses and the training parameters are unchanged.
Result<encoder::EncoderModel<float>> encoder_stage(const PoseSet& set, const BuildOptions& a,
                                                   const std::string& dir,
                                                   std::map<std::string, std::string>& cache_log);

}  // namespace posetree::build_detail
