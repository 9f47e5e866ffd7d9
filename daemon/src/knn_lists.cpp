#include "knn_lists.h"

#include <algorithm>

namespace posetree::daemon::detail {

void score_nearest_lists(const ServedIndex& index, const CodeListsView& lists, const float* query,
                         Workspace& ws, ScoreRange& range) {
  const std::size_t count = lists.list_count;
  ws.list_scored.resize(count);  // within the capacity prepare() reserved
  ScoreRange centroid_range;
  score_run(lists.centroids, 0, static_cast<std::int64_t>(count), query, ws.list_scored.data(),
            centroid_range);
  Workspace::Scored* order = ws.list_scored.data();
  // The lists are ordered lazily, a chunk at a time: most queries stop in the first chunk.
  const std::size_t chunk = std::max<std::size_t>(2 * lists.nprobe, 64);
  std::size_t sorted = 0;
  ws.scored.clear();
  for (std::size_t probed = 0;
       probed < count && (probed < lists.nprobe || ws.scored.size() < lists.min_candidates);
       ++probed) {
    if (probed == sorted) {
      const std::size_t next = std::min(count, sorted + chunk);
      std::partial_sort(order + sorted, order + next, order + count);
      sorted = next;
    }
    const auto list = static_cast<std::uint32_t>(order[probed].frame);
    for (std::uint32_t r = lists.list_start[list]; r < lists.list_start[list + 1]; ++r) {
      const CodeRun run = lists.runs[r];
      const std::size_t at = ws.scored.size();
      ws.scored.resize(at + run.count);  // at most N in all (the runs tile the frames)
      score_run(index.view().code(run.first), run.first, run.count, query, ws.scored.data() + at,
                range);
    }
  }
}

}  // namespace posetree::daemon::detail
