// The KNN scan: squared distances from one query code to a run of stored codes.
#pragma once

#include <cstdint>

#include "posetree/daemon/query_handler.h"

namespace posetree::daemon::detail {

// out[i] = {squared distance of codes[i] to query, first + i} for i < count, where codes holds
// `count` consecutive codes of kCodeDimension floats (frames first, first + 1, ...).
void score_run(const float* codes, std::int64_t first, std::int64_t count, const float* query,
               Workspace::Scored* out);

}  // namespace posetree::daemon::detail
