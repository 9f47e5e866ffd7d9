#include "shards_summary.h"

#include "builder_ranks.h"
#include "posetree/core/process_stats.h"

namespace posetree {

// How the ranks shared sparse AP: edges and rows per rank, what each sent an iteration (8 bytes
// a responsibility or total), the graph's reverse pairs (16 bytes each), time and peak per rank.
nlohmann::json shards_json(const ApShards& s, double seconds_here) {
  const std::vector<double> seconds =
      gather_all(builder_ranks(), std::vector<double>{seconds_here});
  const std::vector<double> peaks =
      gather_all(builder_ranks(), std::vector<double>{peak_rss_mib()});
  std::int64_t edges = 0, sent = 0;
  for (std::size_t r = 0; r < s.edges.size(); ++r) {  // empty when AP came from the cache
    edges += s.edges[r];
    sent += s.r_sent[r] + s.totals_sent[r];
  }
  std::vector<double> share;
  for (std::int64_t e : s.edges) share.push_back(edges > 0 ? static_cast<double>(e) / edges : 0);
  return {{"ranks", s.ranks},
          {"edge_share", share},
          {"edges", s.edges},
          {"rows", s.rows},
          {"r_sent_per_iteration", s.r_sent},
          {"totals_sent_per_iteration", s.totals_sent},
          {"traffic_bytes_per_iteration", sent * 8},
          {"graph_bytes_sent", s.graph_pairs_sent * 16},
          {"seconds_per_rank", seconds},
          {"peak_rss_mib_per_rank", peaks},
          {"resumed_from_iteration", s.resumed_from}};
}

}  // namespace posetree
