// The --json lines that say how the ranks shared a build (abstract and index).
#pragma once

#include <nlohmann/json.hpp>

#include "posetree/abstraction/affinity_propagation.h"

namespace posetree {

// Collective (every rank calls it): the ranks, each one's share of the edges, what each sent an
// iteration, and every rank's `seconds` and peak memory.
nlohmann::json shards_json(const ApShards& s, double seconds);

}  // namespace posetree
