// The browsing handlers: Info, Tree, CenterView, Poses and Clip, each a read of the mapped index.
#include <algorithm>
#include <string_view>
#include <vector>

#include "handlers.h"

namespace posetree::daemon::detail {
namespace {

fb::Offset<fb::String> view_string(fb::FlatBufferBuilder& b, std::string_view s) {
  return b.CreateString(s.data(), s.size());
}

}  // namespace

Outcome handle_info(const ServedIndex& index, const Limits& limits, Workspace& ws) {
  fb::FlatBufferBuilder& b = ws.builder;
  // Built once a load per thread (cached_reply), so strings are shared rather than counted.
  const ClipTagsView* tags = index.view().clip_tags();
  std::vector<fb::Offset<fb::String>> tag_names;
  if (tags != nullptr)
    for (const std::string_view name : tags->names) tag_names.push_back(view_string(b, name));
  std::vector<fb::Offset<pr::ClipInfo>> clips;
  clips.reserve(static_cast<std::size_t>(index.clip_count()));
  std::vector<fb::Offset<fb::String>> clip_tags;
  for (std::int32_t i = 0; i < index.clip_count(); ++i) {
    const ClipView& c = index.view().clips()[i];
    clip_tags.clear();
    if (tags != nullptr)
      for (std::uint32_t t = 0; t < tags->tag_count(i); ++t)
        clip_tags.push_back(tag_names[tags->tags_of(i)[t]]);
    const auto clip_tag_vector = tags != nullptr ? b.CreateVector(clip_tags) : 0;
    const auto name = view_string(b, c.name);
    const auto source = view_string(b, c.source);
    const ClipMirrorsView* mirrors = index.view().clip_mirrors();
    clips.push_back(pr::CreateClipInfo(b, name, source, static_cast<std::uint64_t>(c.first_frame),
                                       static_cast<std::uint32_t>(c.frame_count), clip_tag_vector,
                                       mirrors != nullptr && mirrors->mirrored(i),
                                       mirrors != nullptr ? mirrors->counterpart(i) : -1));
  }
  const auto clip_vector = b.CreateVector(clips);
  const auto tag_vector = b.CreateVector(tag_names);
  const auto build_id = b.CreateString(index.build_id());
  const auto metadata = view_string(b, index.view().metadata_json());
  const auto limit_text = b.CreateString(limits_json(limits));
  std::uint32_t* sizes_out = nullptr;
  const auto sizes =
      b.CreateUninitializedVector(static_cast<std::size_t>(index.level_count()), &sizes_out);
  for (int k = 0; k < index.level_count(); ++k)
    sizes_out[k] = static_cast<std::uint32_t>(index.level_size(k));
  return done(pr::ResponseBody::InfoResponse,
              pr::CreateInfoResponse(b, protocol::kProtocolVersion, build_id, metadata,
                                     static_cast<std::uint64_t>(index.frame_count()),
                                     static_cast<std::uint32_t>(index.exemplar_count()),
                                     index.fps(), index.view().has_codes(), kCodeDimension,
                                     static_cast<std::uint32_t>(index.window_frames()), clip_vector,
                                     limit_text, sizes, tag_vector));
}

Outcome handle_tree(const ServedIndex& index, const pr::TreeRef* ref, Workspace& ws) {
  Outcome failure;
  const ServedTree* served = resolve_tree(index, ref, "tree", ws, failure);
  if (served == nullptr) return failure;
  fb::FlatBufferBuilder& b = ws.builder;
  const UnrootedTree& tree = served->tree;
  pr::Edge* edges_out = nullptr;
  const auto edges = b.CreateUninitializedVectorOfStructs(tree.edges.size(), &edges_out);
  for (std::size_t i = 0; i < tree.edges.size(); ++i)
    edges_out[i] = pr::Edge(tree.edges[i][0], tree.edges[i][1]);
  const auto leaf_count = static_cast<std::size_t>(tree.leaf_count);
  pr::FrameRef* leaves_out = nullptr;
  const auto leaves = b.CreateUninitializedVectorOfStructs(leaf_count, &leaves_out);
  std::uint32_t* nodes_out = nullptr;
  const auto nodes = b.CreateUninitializedVector(leaf_count, &nodes_out);
  std::uint32_t* members_out = nullptr;
  const auto members = b.CreateUninitializedVector(leaf_count, &members_out);
  std::uint64_t* frames_out = nullptr;
  const auto frames = b.CreateUninitializedVector(leaf_count, &frames_out);
  const int level = served->leaf_level;
  for (std::size_t i = 0; i < leaf_count; ++i) {
    const std::int32_t node = served->leaf_nodes[i];
    // Read from the mapping: checked again, so that bytes changed under the daemon stay in bounds.
    const std::int64_t frame = index.level_exemplar_frame(level, node);
    if (frame < 0 || frame >= index.frame_count())
      return fail(ws, pr::StatusCode::Internal,
                  "tree: exemplar %d of level %d: frame %lld is not in the index (was the file "
                  "changed?)",
                  node, level, static_cast<long long>(frame));
    const std::int32_t clip = index.clip_of(frame);
    leaves_out[i] = pr::FrameRef(static_cast<std::uint32_t>(clip),
                                 static_cast<std::uint32_t>(frame - index.first_frame(clip)));
    nodes_out[i] = static_cast<std::uint32_t>(node);
    members_out[i] = static_cast<std::uint32_t>(index.members_of(level, node));
    frames_out[i] = static_cast<std::uint64_t>(index.frames_below(level, node));
  }
  pr::Point* points_out = nullptr;
  const std::vector<float>& layout = served->layout;
  const auto points = b.CreateUninitializedVectorOfStructs(layout.size() / 2, &points_out);
  for (std::size_t i = 0; i < layout.size() / 2; ++i)
    points_out[i] = pr::Point(layout[2 * i], layout[2 * i + 1]);
  const auto parent = b.CreateVector(served->parent);
  pr::TreeResponseBuilder r(b);
  r.add_leaf_count(static_cast<std::uint32_t>(tree.leaf_count));
  r.add_node_count(static_cast<std::uint32_t>(tree.node_count));
  r.add_edges(edges);
  r.add_leaf_exemplars(leaves);
  r.add_layout(points);
  r.add_root(served->root);
  r.add_parent(parent);
  if (ref != nullptr) r.add_tree(ref);
  r.add_leaf_level(static_cast<std::uint32_t>(level));
  r.add_leaf_nodes(nodes);
  r.add_leaf_members(members);
  r.add_leaf_frames(frames);
  return done(pr::ResponseBody::TreeResponse, r.Finish());
}

Outcome handle_center(const ServedIndex& index, const pr::CenterViewRequest& request,
                      Workspace& ws) {
  Outcome failure;
  const ServedTree* served = resolve_tree(index, request.tree(), "center", ws, failure);
  if (served == nullptr) return failure;
  const std::int32_t e = request.exemplar();
  const std::int32_t leaves = served->leaf_count();
  if (e < 0 || e >= leaves)
    return fail(ws, pr::StatusCode::OutOfRange, "center: exemplar %d is not a leaf (0..%d)", e,
                leaves - 1);
  // One pass over the tree in preorder, O(nodes), into the workspace's buffers (a tree holds at
  // most 65536 leaves, so leaf edge counts, at most leaves - 1, fit 16 bits).
  const TreePreorder& tree = served->preorder;
  std::uint16_t* out = nullptr;
  fb::FlatBufferBuilder& b = ws.builder;
  const auto counts = b.CreateUninitializedVector(static_cast<std::size_t>(leaves), &out);
  std::uint16_t furthest = 0;
  if (leaves > 1) {
    edge_counts_from(tree, e, ws.edge_counts.data(), ws.root_path.data());
    for (std::int32_t o = 0; o < leaves; ++o) {
      out[o] = static_cast<std::uint16_t>(ws.edge_counts[tree.position[o]]);
      furthest = std::max(furthest, out[o]);
    }
  } else {
    out[0] = 0;
  }
  return done(pr::ResponseBody::CenterViewResponse,
              pr::CreateCenterViewResponse(b, e, counts, furthest));
}

Outcome handle_poses(const ServedIndex& index, const pr::PosesRequest& request,
                     const Limits& limits, Workspace& ws) {
  const auto* frames = request.frames();
  const std::uint32_t n = frames ? frames->size() : 0;
  if (n == 0) return fail(ws, pr::StatusCode::InvalidArgument, "poses: no frames given");
  if (n > limits.max_list)
    return fail(ws, pr::StatusCode::Oversized, "poses: %u frames, more than the limit %u", n,
                limits.max_list);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::int64_t frame = 0;
    Outcome failure;
    if (!resolve_frame(index, *frames->Get(i), "poses: frames[]", frame, ws, failure))
      return failure;
  }
  fb::FlatBufferBuilder& b = ws.builder;
  float* out = nullptr;
  const auto positions =
      b.CreateUninitializedVector(static_cast<std::size_t>(n) * kPoseFloats, &out);
  for (std::uint32_t i = 0; i < n; ++i) {
    const pr::FrameRef* ref = frames->Get(i);
    const float* pose =
        index.view().pose(index.first_frame(static_cast<std::int32_t>(ref->clip())) + ref->frame());
    std::copy(pose, pose + kPoseFloats, out + static_cast<std::size_t>(i) * kPoseFloats);
  }
  return done(pr::ResponseBody::PosesResponse, pr::CreatePosesResponse(b, positions));
}

Outcome handle_clip(const ServedIndex& index, const pr::ClipRequest& request, const Limits& limits,
                    Workspace& ws) {
  if (request.clip() >= static_cast<std::uint32_t>(index.clip_count()))
    return fail(ws, pr::StatusCode::OutOfRange, "clip: clip %u: the index has %d clips",
                request.clip(), index.clip_count());
  const ClipView& clip = index.view().clips()[request.clip()];
  if (request.start() >= static_cast<std::uint64_t>(clip.frame_count))
    return fail(ws, pr::StatusCode::OutOfRange, "clip: start %u: clip %u has %lld frames",
                request.start(), request.clip(), static_cast<long long>(clip.frame_count));
  const std::uint64_t count = std::min<std::uint64_t>(
      request.count(), static_cast<std::uint64_t>(clip.frame_count) - request.start());
  if (count > limits.max_clip_frames)
    return fail(ws, pr::StatusCode::Oversized,
                "clip: %llu frames, more than the limit %u; ask for a shorter range",
                static_cast<unsigned long long>(count), limits.max_clip_frames);
  fb::FlatBufferBuilder& b = ws.builder;
  const float* first = index.view().pose(clip.first_frame + request.start());
  const auto positions = b.CreateVector(first, count * kPoseFloats);
  return done(pr::ResponseBody::ClipResponse,
              pr::CreateClipResponse(b, request.clip(), request.start(), clip.fps, positions,
                                     index.view().clip_mirrors() != nullptr &&
                                         index.view().clip_mirrors()->mirrored(request.clip())));
}

}  // namespace posetree::daemon::detail
