#include "build_ranks.h"

namespace posetree::build_detail {

RankExchange& ranks_of(const BuildOptions& a) {
  static LocalExchange alone;
  return a.exchange ? *a.exchange : alone;
}

bool all_ok(RankExchange& ex, bool ok) {
  ex.barrier();
  std::int64_t failed = ok ? 0 : 1;
  ex.sum(&failed, 1);
  return failed == 0;
}

std::vector<std::int64_t> clip_starts(const PoseSet& set) {
  std::vector<std::int64_t> starts;
  for (const ClipRecord& c : set.clips) starts.push_back(c.first_frame);
  return starts;
}

}  // namespace posetree::build_detail
