// The KNN scan: squared distances from one query code to a run of stored codes.
#pragma once

#include <cstdint>

#include "posetree/daemon/query_handler.h"

namespace posetree::daemon::detail {

// The least and greatest distance scored so far (what the selection's buckets span).
struct ScoreRange {
  float lowest = __builtin_inff();
  float highest = 0.0f;
};

// out[i] = {squared distance of codes[i] to query, first + i} for i < count, where codes holds
// `count` consecutive codes of kCodeDimension floats (frames first, first + 1, ...); widens
// `range` to the distances.
void score_run(const float* codes, std::int64_t first, std::int64_t count, const float* query,
               Workspace::Scored* out, ScoreRange& range);

}  // namespace posetree::daemon::detail
