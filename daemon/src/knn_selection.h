// KNN's selection: the k nearest candidates, nearest first, no two of a clip closer than a gap.
#pragma once

#include <cstdint>
#include <utility>

#include "code_scan.h"

namespace posetree::daemon::detail {

// ws.scored's candidates in Scored's order (nearest first), made lazily: a counting sort spreads
// them over up to kBuckets buckets of their distance's bits (a NaN ranks as +inf), and a bucket
// is sorted only when it is reached, so the work follows how far down the order a caller reads.
// The scatter is lazy too: first only the nearest buckets holding kNearest candidates or more
// (a KNN request reads a few hundred of some 16,000), the rest when a caller reads past them.
class CandidateOrder {
 public:
  static constexpr std::uint32_t kBuckets = 4096;
  static constexpr std::uint32_t kNearest = 2048;
  // `range` spans the candidates' distances; the order lives in ws.bucketed and ws.histogram.
  CandidateOrder(const ScoreRange& range, Workspace& ws);
  // The next non-empty bucket, sorted; an empty span once every bucket has been given.
  std::pair<const Workspace::Scored*, const Workspace::Scored*> next();

 private:
  // Places the candidates of buckets [from, to) at their buckets' ends in ws.bucketed.
  void scatter(std::uint32_t from, std::uint32_t to);

  Workspace& ws_;
  std::uint32_t lowest_ = 0;  // the keys' least, and their spread over the buckets
  int shift_ = 0;
  std::uint32_t placed_ = 0;  // buckets [0, placed_) are scattered
  std::uint32_t bucket_ = 0;
  std::uint32_t begin_ = 0;
};

// Takes `frame` (squared distance `distance`) as the next result into ws.matches and
// ws.match_frames, and flags its clip's frames closer than `apart_by` to it in ws.blocked.
void take_match(const ServedIndex& index, std::int32_t frame, float distance, std::int64_t apart_by,
                Workspace& ws);

// Greedy selection over ws.scored, nearest first (Scored's order), into ws.matches and
// ws.match_frames: a frame is taken unless an earlier result of its clip lies closer than
// `apart_by` frames; `range` spans the candidates' distances. Taken frames' neighbourhoods stay
// flagged in ws.blocked until clear_taken.
void take_greedily(const ServedIndex& index, std::uint32_t k, std::int64_t apart_by,
                   const ScoreRange& range, Workspace& ws);

// Undoes take_greedily's flags and results.
void clear_taken(const ServedIndex& index, std::int64_t apart_by, Workspace& ws);

}  // namespace posetree::daemon::detail
