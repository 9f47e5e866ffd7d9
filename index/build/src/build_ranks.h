// The build's view of its ranks (one process, or MPI ranks through BuildOptions::exchange): which
// exchange it uses, whether every rank is fine, and where rank boundaries may fall.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/build/build_index.h"
#include "posetree/core/pose_set.h"

namespace posetree::build_detail {

// a.exchange, or a one-process exchange.
RankExchange& ranks_of(const BuildOptions& a);
// Whether every rank is fine: the ranks that wait here (while rank 0 alone runs a stage) wait
// in a barrier that sleeps, then all learn whether any failed, so none waits for a failed one.
bool all_ok(RankExchange& ex, bool ok);
// The first frame of every clip: where rank boundaries may fall.
std::vector<std::int64_t> clip_starts(const PoseSet& set);

}  // namespace posetree::build_detail
