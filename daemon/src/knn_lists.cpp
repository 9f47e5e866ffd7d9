#include "knn_lists.h"

#include <algorithm>

namespace posetree::daemon::detail {
namespace {

// Appends `run`'s frames, scored, to ws.scored.
void score_piece(const CodeRun& run, std::size_t position, const CodeScorer& scorer, Workspace& ws,
                 ScoreRange& range) {
  const std::size_t at = ws.scored.size();
  ws.scored.resize(at + run.count);  // at most N in all (the runs tile the frames)
  scorer.run(run, position, ws.scored.data() + at, range);
}

// Appends list `list`'s frames, scored, to ws.scored: all of them, or with `marked` only the
// frames marked there (each run's marked pieces).
void score_list(const CodeListsView& lists, std::uint32_t list, const CodeScorer& scorer,
                Workspace& ws, ScoreRange& range, const std::uint8_t* marked = nullptr) {
  // Where the list's copies start in the 8-bit copy (one block per list, in run order).
  std::size_t position = scorer.quantized ? scorer.quantized->positions[list] : 0;
  for (std::uint32_t r = lists.list_start[list]; r < lists.list_start[list + 1]; ++r) {
    const CodeRun run = lists.runs[r];
    if (marked == nullptr) {
      score_piece(run, position, scorer, ws, range);
    } else {
      for (std::uint32_t i = 0; i < run.count;) {
        while (i < run.count && !marked[run.first + i]) ++i;
        const std::uint32_t from = i;
        while (i < run.count && marked[run.first + i]) ++i;
        if (i > from) score_piece({run.first + from, i - from}, position + from, scorer, ws, range);
      }
    }
    position += run.count;
  }
}

}  // namespace

void score_nearest_lists(const CodeListsView& lists, const CodeScorer& scorer, Workspace& ws,
                         ScoreRange& range) {
  const std::size_t count = lists.list_count;
  ws.list_scored.resize(count);  // within the capacity prepare() reserved
  ScoreRange centroid_range;
  score_run(lists.centroids, 0, static_cast<std::int64_t>(count), scorer.query,
            ws.list_scored.data(), centroid_range);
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
    score_list(lists, static_cast<std::uint32_t>(order[probed].frame), scorer, ws, range);
  }
}

void score_every_list(const CodeListsView& lists, const CodeScorer& scorer, Workspace& ws,
                      ScoreRange& range, const std::uint8_t* marked) {
  ws.scored.clear();
  for (std::uint32_t list = 0; list < lists.list_count; ++list)
    score_list(lists, list, scorer, ws, range, marked);
}

}  // namespace posetree::daemon::detail
