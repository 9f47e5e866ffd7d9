#include <algorithm>

#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

RowShards row_shards(std::int64_t n, int ranks, const std::vector<std::int64_t>& clip_starts) {
  RowShards s;
  s.bounds.assign(static_cast<std::size_t>(ranks + 1), 0);
  s.bounds[ranks] = n;
  for (int r = 1; r < ranks; ++r) {
    std::int64_t b = n * r / ranks;
    // The clip start nearest the even split (ties: the earlier one), never before the last bound.
    const auto after = std::lower_bound(clip_starts.begin(), clip_starts.end(), b);
    if (!clip_starts.empty()) {
      std::int64_t best = after != clip_starts.end() ? *after : n;
      if (after != clip_starts.begin() && b - *(after - 1) <= best - b) best = *(after - 1);
      b = std::min(best, n);
    }
    s.bounds[r] = std::max(b, s.bounds[r - 1]);
  }
  return s;
}

}  // namespace posetree
