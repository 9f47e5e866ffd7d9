#include <algorithm>

#include <nlohmann/json.hpp>

#include "knn_selection.h"
#include "posetree/daemon/query_handler.h"

namespace posetree::daemon {

void Workspace::prepare(const ServedIndex& index, const Limits& limits) {
  const auto frames = static_cast<std::size_t>(index.frame_count());
  const std::size_t window = limits.max_window_frames;
  edge_counts.assign(static_cast<std::size_t>(index.max_tree_nodes()), 0);
  root_path.assign(static_cast<std::size_t>(index.max_tree_nodes()), 0);
  marked.assign(static_cast<std::size_t>(index.exemplar_count()), 0);
  slices.reserve(limits.max_list);
  marked_list.clear();
  marked_list.reserve(static_cast<std::size_t>(index.exemplar_count()));
  marked_leaves.clear();
  marked_leaves.reserve(static_cast<std::size_t>(index.max_tree_leaves()));
  run_ids.reserve(index.runs().size());
  run_bits.assign((index.runs().size() + 63) / 64, 0);
  // A region's spans and their cut to a filter's allowed frames swap places, so alike.
  const std::size_t span_room =
      index.runs().size() + static_cast<std::size_t>(index.clip_count()) + limits.max_list + 1;
  spans.reserve(span_room);
  clipped.reserve(span_room);
  allowed.reserve(static_cast<std::size_t>(index.clip_count()) + limits.max_list + 1);
  excluded.reserve(limits.max_list);
  const ClipTagsView* tags = index.view().clip_tags();
  tag_marks.assign(tags ? tags->names.size() : 0, 0);
  frame_marks.assign(frames, 0);
  scored.reserve(std::max<std::size_t>(frames, limits.max_list));
  bucketed.reserve(scored.capacity());
  pending.reserve(scored.capacity());
  const CodeListsView* lists = index.view().code_lists();
  list_scored.reserve(lists ? lists->list_count : 0);
  histogram.reserve(detail::CandidateOrder::kBuckets + 1);
  blocked.assign(frames, 0);
  matches.reserve(limits.max_k);
  match_frames.reserve(limits.max_k);
  query_code.assign(kCodeDimension, 0.0f);
  query_offset.assign(kCodeDimension, 0.0f);
  window_xyz.reserve(window * kPoseFloats);
  window_poses.reserve(window * kPoseFloats);
  motions.reserve(limits.max_recluster);
  motion_frames.reserve(limits.max_recluster);
  tree_reply.clear();  // another load's replies
  info_reply.clear();
  prepared_for = index.load_id();
}

std::string limits_json(const Limits& limits) {
  return nlohmann::json{{"max_message_bytes", limits.max_message_bytes},
                        {"max_k", limits.max_k},
                        {"max_list", limits.max_list},
                        {"max_recluster", limits.max_recluster},
                        {"max_window_frames", limits.max_window_frames},
                        {"max_clip_frames", limits.max_clip_frames},
                        {"max_segments", limits.max_segments},
                        {"max_ap_iterations", limits.max_ap_iterations},
                        {"max_recluster_work", limits.max_recluster_work},
                        {"max_queued", limits.max_queued},
                        {"max_in_flight_per_client", limits.max_in_flight_per_client},
                        {"max_queued_replies", limits.max_queued_replies},
                        {"max_queued_reply_bytes", limits.max_queued_reply_bytes},
                        {"max_total_reply_bytes", limits.max_total_reply_bytes},
                        {"max_unread_requests", limits.max_unread_requests},
                        {"max_connections", limits.max_connections},
                        {"tcp_send_buffer_bytes", limits.tcp_send_buffer_bytes},
                        {"max_unacked_reply_bytes", limits.max_unacked_reply_bytes},
                        {"disconnect_unread_seconds", limits.disconnect_unread_seconds},
                        {"ban_seconds", limits.ban_seconds}}
      .dump();
}

}  // namespace posetree::daemon
