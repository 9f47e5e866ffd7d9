// KNN's fast path: only the inverted file's lists nearest to the query are scanned.
#pragma once

#include "code_scan.h"
#include "posetree/format/code_lists.h"

namespace posetree::daemon::detail {

// Scores into ws.scored the frames of the lists whose centroids are nearest to `query`: at least
// `lists.nprobe` lists, and further lists in order until `lists.min_candidates` frames are scored.
void score_nearest_lists(const ServedIndex& index, const CodeListsView& lists, const float* query,
                         Workspace& ws, ScoreRange& range);

}  // namespace posetree::daemon::detail
