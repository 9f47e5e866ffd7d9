// The per-level segment tables of ServedIndex (node_spans), made once per load.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "posetree/daemon/served_index.h"

namespace posetree::daemon::detail {

// The segments of every node of one level: `owner` gives each level-0 exemplar's node on that
// level, `nodes` their count; `by_frame` are the cluster runs in frame order.
NodeSpans make_node_spans(const std::vector<ClusterRun>& by_frame,
                          const std::vector<std::int32_t>& owner, std::int32_t nodes);

}  // namespace posetree::daemon::detail
