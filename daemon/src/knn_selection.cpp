#include "knn_selection.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace posetree::daemon::detail {
namespace {

// A distance's bits, which order non-negative floats (+inf included) as their values. A NaN
// (a code read from a file changed under the daemon) ranks as +inf, so it can neither index past
// the buckets nor break the sort's ordering.
std::uint32_t key_of(float distance) {
  constexpr std::uint32_t kInfinity = 0x7f800000u;
  std::uint32_t key = 0;
  std::memcpy(&key, &distance, sizeof key);
  return key > kInfinity ? kInfinity : key;
}

// The bucket of `key` for keys from `lowest` spread by `shift`, clamped to the last bucket.
std::uint32_t bucket_of(std::uint32_t key, std::uint32_t lowest, int shift, std::uint32_t buckets) {
  const std::uint32_t b = key > lowest ? (key - lowest) >> shift : 0;
  return b < buckets ? b : buckets - 1;
}

// Sets ws.blocked to `flag` for the frames of `frame`'s clip closer than `apart_by` to it.
void flag_neighbourhood(const ServedIndex& index, std::int32_t frame, std::int32_t clip,
                        std::int64_t apart_by, std::uint8_t flag, Workspace& ws) {
  const std::int64_t first = index.first_frame(clip);
  const std::int64_t clip_end = first + index.view().clips()[clip].frame_count;
  const std::int64_t from = std::max(first, frame - (apart_by - 1));
  const std::int64_t to = std::min(clip_end, frame + apart_by);
  std::fill(ws.blocked.begin() + from, ws.blocked.begin() + to, flag);
}

}  // namespace

CandidateOrder::CandidateOrder(const ScoreRange& range, Workspace& ws) : ws_(ws) {
  const std::size_t m = ws.scored.size();
  const Workspace::Scored* s = ws.scored.data();
  lowest_ = std::min(key_of(range.lowest), key_of(range.highest));
  const std::uint32_t highest = key_of(range.highest);
  while (((highest - lowest_) >> shift_) >= kBuckets) ++shift_;
  // end[b] = where bucket b ends in ws.bucketed, once every bucket is scattered.
  std::vector<std::uint32_t>& end = ws.histogram;
  end.assign(kBuckets + 1, 0);
  for (std::size_t i = 0; i < m; ++i)
    ++end[bucket_of(key_of(s[i].distance), lowest_, shift_, kBuckets) + 1];
  // end[b + 1] counts bucket b: the nearest buckets that hold kNearest are scattered first.
  std::uint32_t first = 1;
  for (std::uint32_t held = end[1]; first < kBuckets && held < kNearest; ++first)
    held += end[first + 1];
  for (std::uint32_t b = 1; b <= kBuckets; ++b) end[b] += end[b - 1];
  ws.bucketed.resize(m);
  scatter(0, first);
  if (m == 0) bucket_ = kBuckets;
}

void CandidateOrder::scatter(std::uint32_t from, std::uint32_t to) {
  // end[b] is where bucket b starts until its candidates are placed, and then where it ends.
  std::uint32_t* end = ws_.histogram.data();
  const Workspace::Scored* s = ws_.scored.data();
  for (std::size_t i = 0, m = ws_.scored.size(); i < m; ++i) {
    const std::uint32_t key = key_of(s[i].distance);
    const std::uint32_t b = bucket_of(key, lowest_, shift_, kBuckets);
    if (b < from || b >= to) continue;
    Workspace::Scored& slot = ws_.bucketed[end[b]++];
    slot = s[i];
    std::memcpy(&slot.distance, &key, sizeof key);  // NaN became +inf
  }
  placed_ = to;
}

std::pair<const Workspace::Scored*, const Workspace::Scored*> CandidateOrder::next() {
  Workspace::Scored* ordered = ws_.bucketed.data();
  while (bucket_ < kBuckets) {
    if (bucket_ == placed_) scatter(placed_, kBuckets);
    const std::uint32_t begin = begin_;
    const std::uint32_t end = ws_.histogram[bucket_++];
    begin_ = end;
    if (begin == end) continue;
    std::sort(ordered + begin, ordered + end);
    return {ordered + begin, ordered + end};
  }
  return {ordered, ordered};
}

void take_match(const ServedIndex& index, std::int32_t frame, float distance, std::int64_t apart_by,
                Workspace& ws) {
  const std::int32_t clip = index.clip_of(frame);
  ws.matches.emplace_back(static_cast<std::uint32_t>(clip),
                          static_cast<std::uint32_t>(frame - index.first_frame(clip)),
                          std::sqrt(distance));
  ws.match_frames.push_back(frame);
  flag_neighbourhood(index, frame, clip, apart_by, 1, ws);
}

// Each frame is flagged at most twice, as results of one clip are at least apart_by apart.
void take_greedily(const ServedIndex& index, std::uint32_t k, std::int64_t apart_by,
                   const ScoreRange& range, Workspace& ws) {
  CandidateOrder order(range, ws);
  while (ws.matches.size() < k) {
    const auto [begin, end] = order.next();
    if (begin == end) return;
    for (const Workspace::Scored* c = begin; c != end && ws.matches.size() < k; ++c) {
      if (!ws.blocked[static_cast<std::size_t>(c->frame)])
        take_match(index, c->frame, c->distance, apart_by, ws);
    }
  }
}

void clear_taken(const ServedIndex& index, std::int64_t apart_by, Workspace& ws) {
  for (const std::int32_t frame : ws.match_frames)
    flag_neighbourhood(index, frame, index.clip_of(frame), apart_by, 0, ws);
  ws.matches.clear();
  ws.match_frames.clear();
}

}  // namespace posetree::daemon::detail
