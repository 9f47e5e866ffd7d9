#include "knn_refine.h"

#include <utility>

#include "knn_selection.h"

namespace posetree::daemon::detail {

bool take_refined(const ServedIndex& index, const CodeScorer& exact, float bound, std::uint32_t k,
                  std::int64_t apart_by, const ScoreRange& approximate_range, Workspace& ws) {
  take_greedily(index, k, apart_by, approximate_range, ws);
  if (ws.matches.size() < k) {
    clear_taken(index, apart_by, ws);
    return false;
  }
  const float kth = ws.matches.back().distance();
  clear_taken(index, apart_by, ws);
  // The bound, widened for float rounding in either distance (relative 1e-5 is ample for sums
  // of 128 squares).
  const float margin = bound * 1.001f + 1e-4f + kth * 1e-5f;
  const float reach = kth + 2 * margin;
  // A candidate whose exact distance is within reach has an approximate one within reach + margin.
  const float admitted = (reach + margin) * (reach + margin);
  ws.bucketed.resize(ws.scored.size());  // within capacity: the same as scored's
  std::size_t kept = 0;
  ScoreRange range;
  for (const Workspace::Scored& s : ws.scored) {
    if (s.distance <= admitted) {
      const CodeRun frame{static_cast<std::uint32_t>(s.frame), 1};
      exact.run(frame, 0, &ws.bucketed[kept++], range);
    }
  }
  ws.bucketed.resize(kept);
  std::swap(ws.scored, ws.bucketed);
  take_greedily(index, k, apart_by, range, ws);
  // Every candidate within reach was re-scored, so the greedy's choices up to reach are the exact
  // ones; beyond it they might not be.
  if (ws.matches.size() == k && ws.matches.back().distance() <= reach) return true;
  clear_taken(index, apart_by, ws);
  return false;
}

}  // namespace posetree::daemon::detail
