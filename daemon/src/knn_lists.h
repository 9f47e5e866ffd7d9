// KNN's fast path: only the inverted file's lists nearest to the query are scanned.
#pragma once

#include "code_scan.h"
#include "posetree/format/code_lists.h"

namespace posetree::daemon::detail {

// Scores with `scorer` into ws.scored the frames of the lists whose centroids are nearest to its
// query: at least `lists.nprobe` lists, and further lists in order until `lists.min_candidates`
// frames are scored. The lists, and so the candidates, are the same whichever way they are scored.
void score_nearest_lists(const CodeListsView& lists, const CodeScorer& scorer, Workspace& ws,
                         ScoreRange& range);

// Scores every frame with `scorer`, list by list (the runs tile the frames); with `marked`, only
// the frames f with marked[f] set.
void score_every_list(const CodeListsView& lists, const CodeScorer& scorer, Workspace& ws,
                      ScoreRange& range, const std::uint8_t* marked = nullptr);

}  // namespace posetree::daemon::detail
