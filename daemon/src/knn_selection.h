// KNN's selection: the k nearest candidates, nearest first, no two of a clip closer than a gap.
#pragma once

#include <cstdint>

#include "code_scan.h"

namespace posetree::daemon::detail {

// Greedy selection over ws.scored, nearest first (Scored's order), into ws.matches and
// ws.match_frames: a frame is taken unless an earlier result of its clip lies closer than
// `apart_by` frames; `range` spans the candidates' distances. Taken frames' neighbourhoods stay
// flagged in ws.blocked until clear_taken.
void take_greedily(const ServedIndex& index, std::uint32_t k, std::int64_t apart_by,
                   const ScoreRange& range, Workspace& ws);

// Undoes take_greedily's flags and results.
void clear_taken(const ServedIndex& index, std::int64_t apart_by, Workspace& ws);

}  // namespace posetree::daemon::detail
