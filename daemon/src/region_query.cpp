#include <algorithm>

#include "frame_filter.h"
#include "handlers.h"

namespace posetree::daemon::detail {

bool mark_region(const ServedIndex& index, const pr::TreeRef* ref,
                 const fb::Vector<std::int32_t>* nodes, const Limits& limits, Workspace& ws,
                 Outcome& failure) {
  const ServedTree* tree = resolve_tree(index, ref, "region", ws, failure);
  if (tree == nullptr) return false;
  if (nodes == nullptr || nodes->size() == 0) {
    failure = fail(ws, pr::StatusCode::InvalidArgument, "region: no tree nodes given");
    return false;
  }
  if (nodes->size() > limits.max_list) {
    failure = fail(ws, pr::StatusCode::Oversized, "region: %u nodes, more than the limit %u",
                   nodes->size(), limits.max_list);
    return false;
  }
  // Each node is a slice of the leaf order; slices of a tree nest or are disjoint, so sorting
  // them and marking each leaf once keeps a request of many nested nodes linear in the leaves.
  ws.slices.clear();
  for (std::uint32_t i = 0; i < nodes->size(); ++i) {
    const std::int32_t node = nodes->Get(i);
    if (node < 0 || node >= tree->node_count()) {
      failure =
          fail(ws, pr::StatusCode::OutOfRange, "region: nodes[%u] = %d is not a tree node (0..%d)",
               i, node, tree->node_count() - 1);
      return false;
    }
    ws.slices.emplace_back(tree->leaf_begin[node], tree->leaf_end[node]);
  }
  std::sort(ws.slices.begin(), ws.slices.end());
  ws.single_node = {-1, -1};
  // A leaf stands for the level-0 exemplars below it: one range of level0_order (on level 0,
  // the range of the exemplar itself).
  const int level = tree->leaf_level;
  const std::vector<std::int32_t>& order = index.level0_order();
  std::int32_t covered = 0;
  for (const auto& [begin, end] : ws.slices) {
    for (std::int32_t p = std::max(begin, covered); p < end; ++p) {
      const std::int32_t leaf = tree->leaf_order[p];
      ws.marked_leaves.push_back(leaf);
      const auto [first, last] = index.level0_range(level, tree->leaf_nodes[leaf]);
      for (std::int32_t q = first; q < last; ++q) {
        ws.marked[order[q]] = 1;
        ws.marked_list.push_back(order[q]);
      }
    }
    covered = std::max(covered, end);
  }
  if (ws.marked_leaves.size() == 1 && level >= 1)  // one node: its segments are in a table
    ws.single_node = {level, tree->leaf_nodes[ws.marked_leaves[0]]};
  return true;
}

void clear_marks(Workspace& ws) {
  for (const std::int32_t e : ws.marked_list) ws.marked[e] = 0;
  ws.marked_list.clear();
  ws.marked_leaves.clear();
}

void collect_spans(const ServedIndex& index, std::uint32_t min_length, Workspace& ws) {
  ws.spans.clear();
  if (ws.single_node.first >= 1) {
    const NodeSpans& table = index.node_spans(ws.single_node.first);
    const auto node = static_cast<std::size_t>(ws.single_node.second);
    for (std::int64_t i = table.begin[node]; i < table.begin[node + 1]; ++i) {
      const FrameSpan& span = table.spans[static_cast<std::size_t>(i)];
      if (span.end - span.start >= static_cast<std::int64_t>(min_length)) ws.spans.push_back(span);
    }
    return;
  }
  ws.run_ids.clear();
  std::int64_t marked_runs = 0;
  for (const std::int32_t e : ws.marked_list)
    marked_runs += index.runs_end(e) - index.runs_begin(e);
  const std::vector<ClusterRun>& by_frame = index.runs_by_frame();
  // ws.run_ids holds ranks in frame order: plain integers sort several times faster than run
  // indices compared through their starts.
  if (marked_runs * 16 > static_cast<std::int64_t>(ws.run_bits.size())) {
    // A large region: its runs' ranks as bits, read back in order, beat sorting them (one word
    // per 64 runs of the library to scan, each cleared as it is read).
    for (const std::int32_t e : ws.marked_list) {
      for (std::int64_t r = index.runs_begin(e); r < index.runs_end(e); ++r) {
        const auto rank = static_cast<std::uint64_t>(index.frame_rank(r));
        ws.run_bits[rank / 64] |= std::uint64_t{1} << (rank % 64);
      }
    }
    for (std::size_t w = 0; w < ws.run_bits.size(); ++w) {
      for (std::uint64_t bits = ws.run_bits[w]; bits != 0; bits &= bits - 1)
        ws.run_ids.push_back(static_cast<std::int64_t>(w * 64 + __builtin_ctzll(bits)));
      ws.run_bits[w] = 0;
    }
  } else {
    for (const std::int32_t e : ws.marked_list) {
      for (std::int64_t r = index.runs_begin(e); r < index.runs_end(e); ++r)
        ws.run_ids.push_back(index.frame_rank(r));
    }
    std::sort(ws.run_ids.begin(), ws.run_ids.end());
  }
  ws.spans.clear();
  const auto flush = [&](const FrameSpan& span) {
    if (span.end - span.start >= static_cast<std::int64_t>(min_length)) ws.spans.push_back(span);
  };
  FrameSpan open{0, 0, -1};
  for (const std::int64_t rank : ws.run_ids) {
    const ClusterRun& run = by_frame[static_cast<std::size_t>(rank)];
    if (run.clip == open.clip && run.start == open.end) {
      open.end = run.end;  // runs of two marked exemplars that touch form one segment
      continue;
    }
    if (open.clip >= 0) flush(open);
    open = FrameSpan{run.start, run.end, run.clip};
  }
  if (open.clip >= 0) flush(open);
}

Outcome handle_region(const ServedIndex& index, const pr::RegionRequest& request,
                      const Limits& limits, Workspace& ws) {
  Outcome failure;
  if (!resolve_filter(index, request.filter(), "region", limits, ws, failure)) return failure;
  if (!mark_region(index, request.tree(), request.nodes(), limits, ws, failure)) return failure;
  collect_allowed_spans(index, request.min_length(), ws);
  const std::size_t total = ws.spans.size();
  const std::size_t shown = std::min<std::size_t>({total, request.limit(), limits.max_segments});
  std::uint64_t frames = 0;
  for (const FrameSpan& s : ws.spans) frames += static_cast<std::uint64_t>(s.end - s.start);

  fb::FlatBufferBuilder& b = ws.builder;
  pr::Segment* out = nullptr;
  const auto segments = b.CreateUninitializedVectorOfStructs(shown, &out);
  for (std::size_t i = 0; i < shown; ++i) {
    const FrameSpan& s = ws.spans[i];
    const std::int64_t first = index.first_frame(s.clip);
    out[i] =
        pr::Segment(static_cast<std::uint32_t>(s.clip), static_cast<std::uint32_t>(s.start - first),
                    static_cast<std::uint32_t>(s.end - first),
                    static_cast<std::uint32_t>((s.start + s.end - 1) / 2 - first));
  }
  std::int32_t* ex = nullptr;
  const auto exemplars = b.CreateUninitializedVector(ws.marked_list.size(), &ex);
  if (ws.marked_list.size() * 16 > ws.marked.size()) {  // many: read the marks in order
    std::size_t at = 0;
    for (std::size_t e = 0; e < ws.marked.size(); ++e)
      if (ws.marked[e]) ex[at++] = static_cast<std::int32_t>(e);
  } else {
    std::copy(ws.marked_list.begin(), ws.marked_list.end(), ex);
    std::sort(ex, ex + ws.marked_list.size());
  }
  std::int32_t* leaf_out = nullptr;
  const auto leaves = b.CreateUninitializedVector(ws.marked_leaves.size(), &leaf_out);
  std::copy(ws.marked_leaves.begin(), ws.marked_leaves.end(), leaf_out);
  std::sort(leaf_out, leaf_out + ws.marked_leaves.size());
  clear_marks(ws);
  return done(pr::ResponseBody::RegionResponse,
              pr::CreateRegionResponse(b, segments, static_cast<std::uint32_t>(total), frames,
                                       exemplars, leaves));
}

}  // namespace posetree::daemon::detail
