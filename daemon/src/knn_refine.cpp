#include "knn_refine.h"

#include <algorithm>
#include <cmath>

#include "knn_selection.h"

namespace posetree::daemon::detail {
namespace {

// The least exact squared distance a candidate of approximate squared distance `approximate` can
// have: the bound, widened for float rounding in either distance (relative 2e-5 and 1e-4 are ample
// for sums of 128 squares).
float lower_bound_squared(float approximate, float bound) {
  const float lower = std::sqrt(approximate) * (1 - 2e-5f) - (bound * 1.001f + 1e-4f);
  return lower > 0 ? lower * lower : 0;
}

// ws.pending is a min-heap in Scored's order.
bool later(const Workspace::Scored& a, const Workspace::Scored& b) {
  return b < a;
}

// Takes the waiting candidates nearer than `reach` (squared; all of them when `all`), nearest
// first, while fewer than k results are taken; drops those a result has blocked since.
void take_waiting(const ServedIndex& index, std::uint32_t k, std::int64_t apart_by, float reach,
                  bool all, Workspace& ws) {
  std::vector<Workspace::Scored>& pending = ws.pending;
  while (!pending.empty() && (all || pending.front().distance < reach) && ws.matches.size() < k) {
    std::pop_heap(pending.begin(), pending.end(), later);
    const Workspace::Scored next = pending.back();
    pending.pop_back();
    if (!ws.blocked[static_cast<std::size_t>(next.frame)])
      take_match(index, next.frame, next.distance, apart_by, ws);
  }
}

// Asks for the float codes of the candidates in [begin, end) not blocked yet (the ones that may
// be scored), each 512 bytes at a random place in the file.
void prefetch_codes(const float* codes, const Workspace::Scored* begin,
                    const Workspace::Scored* end, const Workspace& ws) {
  constexpr int kLine = 64 / sizeof(float);
  for (const Workspace::Scored* c = begin; c != end; ++c) {
    if (ws.blocked[static_cast<std::size_t>(c->frame)]) continue;
    const float* code = codes + static_cast<std::size_t>(c->frame) * kCodeDimension;
    for (int d = 0; d < kCodeDimension; d += kLine) __builtin_prefetch(code + d);
  }
}

}  // namespace

void take_rescored(const ServedIndex& index, const CodeScorer& exact, float bound, std::uint32_t k,
                   std::int64_t apart_by, const ScoreRange& range, Workspace& ws) {
  CandidateOrder order(range, ws);
  ws.pending.clear();
  ScoreRange unused;
  // One bucket ahead, so that its codes' cache misses overlap this bucket's work.
  auto bucket = order.next();
  while (bucket.first != bucket.second && ws.matches.size() < k) {
    const auto ahead = order.next();
    prefetch_codes(exact.codes, ahead.first, ahead.second, ws);
    for (const Workspace::Scored* c = bucket.first; c != bucket.second; ++c) {
      // Every candidate not yet visited is at least this far, so the waiting ones nearer are
      // taken in exact order.
      take_waiting(index, k, apart_by, lower_bound_squared(c->distance, bound), false, ws);
      if (ws.matches.size() == k) return;
      // A blocked frame stays blocked for this request: never worth scoring.
      if (ws.blocked[static_cast<std::size_t>(c->frame)]) continue;
      Workspace::Scored scored;
      exact.run(CodeRun{static_cast<std::uint32_t>(c->frame), 1}, 0, &scored, unused);
      if (!(scored.distance <= __builtin_inff())) scored.distance = __builtin_inff();  // NaN
      ws.pending.push_back(scored);
      std::push_heap(ws.pending.begin(), ws.pending.end(), later);
    }
    bucket = ahead;
  }
  take_waiting(index, k, apart_by, 0, true, ws);
}

}  // namespace posetree::daemon::detail
