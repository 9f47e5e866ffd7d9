#include "node_spans.h"

namespace posetree::daemon::detail {

NodeSpans make_node_spans(const std::vector<ClusterRun>& by_frame,
                          const std::vector<std::int32_t>& owner, std::int32_t nodes) {
  // Two passes over the runs in frame order: count each node's segments, then place them; a run
  // that starts where its node's open segment ends (same clip) extends it.
  const auto n = static_cast<std::size_t>(nodes);
  std::vector<std::int64_t> open_end(n, -1);
  std::vector<std::int32_t> open_clip(n, -1);
  NodeSpans out;
  out.begin.assign(n + 1, 0);
  for (const ClusterRun& run : by_frame) {
    const auto node = static_cast<std::size_t>(owner[static_cast<std::size_t>(run.exemplar)]);
    if (open_clip[node] != run.clip || open_end[node] != run.start) ++out.begin[node + 1];
    open_clip[node] = run.clip;
    open_end[node] = run.end;
  }
  for (std::size_t i = 1; i <= n; ++i) out.begin[i] += out.begin[i - 1];
  out.spans.resize(static_cast<std::size_t>(out.begin[n]));
  std::vector<std::int64_t> next(out.begin.begin(), out.begin.end() - 1);
  for (const ClusterRun& run : by_frame) {
    const auto node = static_cast<std::size_t>(owner[static_cast<std::size_t>(run.exemplar)]);
    const std::int64_t at = next[node];
    if (at > out.begin[node] && out.spans[static_cast<std::size_t>(at - 1)].clip == run.clip &&
        out.spans[static_cast<std::size_t>(at - 1)].end == run.start) {
      out.spans[static_cast<std::size_t>(at - 1)].end = run.end;
    } else {
      out.spans[static_cast<std::size_t>(at)] = FrameSpan{run.start, run.end, run.clip};
      ++next[node];
    }
  }
  return out;
}

}  // namespace posetree::daemon::detail
