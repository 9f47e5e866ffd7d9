// Sharded sparse AP's checkpoints: each rank's R and A (and the convergence state) in one file a
// rank, written atomically with a CRC-32, and a manifest naming the last iteration all ranks saved.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "posetree/abstraction/rank_exchange.h"
#include "posetree/core/result.h"

namespace posetree {

struct ApCheckpoint {
  int iterations = 0;  // done when it was taken
  int unchanged = 0;   // the convergence test's count of unchanged iterations
  std::vector<double> r, a, r_self, a_self;
  std::vector<char> exemplar;
};

// Collective: every rank writes its file, then rank 0 the manifest (after all have), then each
// removes its older files. `fingerprint` ties the files to the graph shard and the parameters.
Status write_ap_checkpoint(const std::string& dir, std::uint32_t fingerprint, const ApCheckpoint& c,
                           RankExchange& exchange);

// Collective: the manifest's checkpoint when every rank's file is whole (CRC), has this
// fingerprint and these sizes; else none (and `why` says what was wrong, on any rank's behalf).
std::optional<ApCheckpoint> read_ap_checkpoint(const std::string& dir, std::uint32_t fingerprint,
                                               std::int64_t edges, std::int64_t rows,
                                               RankExchange& exchange, std::string* why);

}  // namespace posetree
