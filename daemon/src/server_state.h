// What the server's threads share: the index now served (swapped whole on reload), the counters,
// the limits and the stop flag long requests watch.
#pragma once

#include <atomic>
#include <memory>

#include "posetree/daemon/limits.h"
#include "posetree/daemon/request_stats.h"
#include "posetree/daemon/served_index.h"

namespace posetree::daemon {

struct Shared {
  std::shared_ptr<const ServedIndex> index;  // read and swapped with std::atomic_load/store
  RequestStats stats;
  Limits limits;
  std::atomic<bool> stopping{false};
};

}  // namespace posetree::daemon
