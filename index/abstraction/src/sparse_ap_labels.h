// Sparse AP's last step, as scikit-learn's: the candidate exemplars refined with exact
// similarities and every pose assigned, with the poses' rows and the clusters split over ranks.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

// Every pose's exemplar (global frame), on every rank; `candidates` are all ranks' (sorted).
std::vector<std::int64_t> sparse_ap_labels(const float* poses, std::int64_t n,
                                           std::vector<std::int64_t> candidates, double preference,
                                           int threads, const RowShards& shards,
                                           RankExchange& exchange);

}  // namespace posetree
