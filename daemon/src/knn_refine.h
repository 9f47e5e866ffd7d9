// KNN from the codes' 8-bit copy: the approximate distances order the candidates, and a candidate
// is scored exactly only when its approximate distance no longer rules it out, so the answer is
// the exact scan's.
#pragma once

#include <cstdint>

#include "code_scan.h"

namespace posetree::daemon::detail {

// With ws.scored holding approximate distances (each within `bound` of its exact one, `range`
// spanning them), takes into ws.matches what take_greedily over every candidate's exact distance
// would take. Candidates are visited nearest first by approximate distance; each one not already
// blocked by a result is scored exactly with `exact` and waits in ws.pending; the nearest waiting
// one is taken (or dropped, if a result has blocked it since) as soon as its exact distance lies
// below every unvisited candidate's lower bound (approximate distance less the bound).
void take_rescored(const ServedIndex& index, const CodeScorer& exact, float bound, std::uint32_t k,
                   std::int64_t apart_by, const ScoreRange& range, Workspace& ws);

}  // namespace posetree::daemon::detail
