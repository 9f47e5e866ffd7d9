// KNN from the codes' 8-bit copy: the approximate distances decide which few candidates can be in
// the answer, and only those are scored exactly, so the answer is the exact scan's.
#pragma once

#include <cstdint>

#include "code_scan.h"

namespace posetree::daemon::detail {

// With ws.scored holding approximate distances (each within `bound` of its exact one), takes
// into ws.matches what take_greedily over every candidate's exact distance would take: the
// approximate k-th result's distance r bounds the exact answer's reach at r + 2 bound (checked
// afterwards), so every candidate within it is re-scored with `exact` and the rest never are.
// False, with nothing taken, when the check fails (the exact answer reaches further, or there
// are fewer than k results): the caller then scores every candidate exactly. ws.scored holds the
// re-scored candidates afterwards.
bool take_refined(const ServedIndex& index, const CodeScorer& exact, float bound, std::uint32_t k,
                  std::int64_t apart_by, const ScoreRange& approximate_range, Workspace& ws);

}  // namespace posetree::daemon::detail
