#include "posetree/daemon/query_handler.h"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include "handlers.h"

namespace posetree::daemon {

namespace detail {

Outcome fail(Workspace& ws, pr::StatusCode code, const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  std::vsnprintf(ws.message, sizeof ws.message, format, args);
  va_end(args);
  return Outcome{code, pr::ResponseBody::NONE, {}};
}

bool resolve_frame(const ServedIndex& index, const pr::FrameRef& ref, const char* field,
                   std::int64_t& frame, Workspace& ws, Outcome& failure) {
  if (ref.clip() >= static_cast<std::uint32_t>(index.clip_count())) {
    failure = fail(ws, pr::StatusCode::OutOfRange, "%s clip %u: the index has %d clips", field,
                   ref.clip(), index.clip_count());
    return false;
  }
  const ClipView& clip = index.view().clips()[ref.clip()];
  if (ref.frame() >= static_cast<std::uint64_t>(clip.frame_count)) {
    failure = fail(ws, pr::StatusCode::OutOfRange, "%s frame %u: clip %u has %lld frames", field,
                   ref.frame(), ref.clip(), static_cast<long long>(clip.frame_count));
    return false;
  }
  frame = clip.first_frame + ref.frame();
  return true;
}

const ServedTree* resolve_tree(const ServedIndex& index, const pr::TreeRef* ref, const char* field,
                               Workspace& ws, Outcome& failure) {
  if (ref == nullptr) return &index.top_tree();
  const int top = index.level_count() - 1;
  if (ref->level() < 1 || ref->level() > static_cast<std::uint32_t>(top)) {
    failure = top == 0 ? fail(ws, pr::StatusCode::OutOfRange,
                              "%s: tree level %u: the index has one level, only the top tree",
                              field, ref->level())
                       : fail(ws, pr::StatusCode::OutOfRange, "%s: tree level %u is not in 1..%d",
                              field, ref->level(), top);
    return nullptr;
  }
  const int level = static_cast<int>(ref->level());
  if (ref->node() >= static_cast<std::uint64_t>(index.level_size(level))) {
    failure = fail(ws, pr::StatusCode::OutOfRange,
                   "%s: tree node %u is not an exemplar of level %d (0..%lld)", field, ref->node(),
                   level, static_cast<long long>(index.level_size(level) - 1));
    return nullptr;
  }
  return &index.group_tree(level, static_cast<std::int32_t>(ref->node()));
}

namespace {

fb::Offset<fb::String> view_string(fb::FlatBufferBuilder& b, std::string_view s) {
  return b.CreateString(s.data(), s.size());
}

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

// A "Vm...:  1234 kB" line of /proc/self/status, in KiB (0 where unreadable).
std::uint64_t proc_status_kib(const char* key) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0;
  char line[256];
  unsigned long long value = 0;
  const std::size_t key_length = std::strlen(key);
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, key, key_length) == 0) {
      std::sscanf(line + key_length, ": %llu", &value);
      break;
    }
  }
  std::fclose(f);
  return value;
}

// A level that other threads move, as Stats reports it (never below 0).
std::uint64_t level(const std::atomic<std::int64_t>& value) {
  const std::int64_t v = value.load(std::memory_order_relaxed);
  return v > 0 ? static_cast<std::uint64_t>(v) : 0;
}

Outcome handle_stats(const RequestStats& stats, Workspace& ws) {
  fb::FlatBufferBuilder& b = ws.builder;
  fb::Offset<pr::RequestStats> rows[kRequestTypes];
  for (int t = 0; t < kRequestTypes; ++t) {
    const RequestStats::Summary s = stats.summary(t);
    rows[t] = pr::CreateRequestStats(b, b.CreateString(request_type_name(t)), s.served, s.errors,
                                     s.p50_us, s.p99_us, s.p999_us);
  }
  const auto list = b.CreateVector(rows, kRequestTypes);
  using Event = RequestStats::Event;
  return done(
      pr::ResponseBody::StatsResponse,
      pr::CreateStatsResponse(
          b, stats.uptime_s(), list, stats.reloads(), proc_status_kib("VmRSS"),
          proc_status_kib("VmHWM"), stats.events(Event::kBusy), stats.events(Event::kExpired),
          stats.events(Event::kDroppedReply), stats.events(Event::kReloadRefused),
          stats.events(Event::kDetachedCopy), level(stats.connections),
          stats.events(Event::kRefusedConnection), stats.events(Event::kRefusedAuth),
          level(stats.queued_reply_bytes), stats.events(Event::kRefusedReplyBytes)));
}

// The body of a request whose body_type names it; absent is Malformed, never dereferenced (a
// union value is optional, so the Verifier passes a body_type without a body).
template <class Body, class Handler>
Outcome with_body(const Body* body, const char* type_name, Workspace& ws, Handler&& handler) {
  if (body == nullptr)
    return fail(ws, pr::StatusCode::Malformed, "request: body_type is %s but body is absent",
                type_name);
  return handler(*body);
}

Outcome dispatch(const ServedIndex& index, const pr::Request& request, const Limits& limits,
                 const RequestStats& stats, Workspace& ws) {
  // Info and Stats bodies have no fields, and Tree's is optional, so an absent one asks the same
  // question.
  switch (request.body_type()) {
    case pr::RequestBody::InfoRequest:
      return handle_info(index, limits, ws);
    case pr::RequestBody::TreeRequest: {
      const pr::TreeRequest* tree = request.body_as_TreeRequest();
      return handle_tree(index, tree ? tree->tree() : nullptr, ws);
    }
    case pr::RequestBody::CenterViewRequest:
      return with_body(request.body_as_CenterViewRequest(), "CenterViewRequest", ws,
                       [&](const auto& r) { return handle_center(index, r, ws); });
    case pr::RequestBody::RegionRequest:
      return with_body(request.body_as_RegionRequest(), "RegionRequest", ws,
                       [&](const auto& r) { return handle_region(index, r, limits, ws); });
    case pr::RequestBody::KnnRequest:
      return with_body(request.body_as_KnnRequest(), "KnnRequest", ws,
                       [&](const auto& r) { return handle_knn(index, r, limits, ws); });
    case pr::RequestBody::ReclusterRequest:
      return with_body(request.body_as_ReclusterRequest(), "ReclusterRequest", ws,
                       [&](const auto& r) { return handle_recluster(index, r, limits, ws); });
    case pr::RequestBody::PosesRequest:
      return with_body(request.body_as_PosesRequest(), "PosesRequest", ws,
                       [&](const auto& r) { return handle_poses(index, r, limits, ws); });
    case pr::RequestBody::ClipRequest:
      return with_body(request.body_as_ClipRequest(), "ClipRequest", ws,
                       [&](const auto& r) { return handle_clip(index, r, limits, ws); });
    case pr::RequestBody::StatsRequest:
      return handle_stats(stats, ws);
    case pr::RequestBody::NONE:
      return fail(ws, pr::StatusCode::UnknownRequest, "request: no body");
  }
  return fail(ws, pr::StatusCode::UnknownRequest, "request: body type %d is unknown to this daemon",
              static_cast<int>(request.body_type()));
}

// dispatch, with any exception (an allocation that failed, above all) as an Internal reply.
Outcome dispatch_safely(const ServedIndex& index, const pr::Request& request, const Limits& limits,
                        const RequestStats& stats, Workspace& ws) {
  try {
    return dispatch(index, request, limits, stats, ws);
  } catch (const std::bad_alloc&) {
    return fail(ws, pr::StatusCode::Internal, "request: out of memory while answering");
  } catch (const std::exception& e) {
    return fail(ws, pr::StatusCode::Internal, "request: %s", e.what());
  }
}

// The request in `bytes`, or nullptr when it is not one this daemon can read.
const pr::Request* verified_request(const std::uint8_t* bytes, std::size_t size) {
  // Bounds on depth and table count keep the verifier's own work bounded.
  fb::Verifier verifier(bytes, size, /*max_depth=*/16, /*max_tables=*/1u << 20);
  if (size < 8 || !fb::BufferHasIdentifier(bytes, protocol::kRequestIdentifier) ||
      !verifier.VerifyBuffer<pr::Request>(protocol::kRequestIdentifier))
    return nullptr;
  return fb::GetRoot<pr::Request>(bytes);
}

}  // namespace
}  // namespace detail

RequestTraits classify_request(const void* data, std::size_t size, const Limits& limits) {
  using namespace detail;
  constexpr std::size_t kSmallRequest = 64 * 1024;
  RequestTraits traits;
  if (size > limits.max_message_bytes) return traits;  // refused unread
  const pr::Request* request = verified_request(static_cast<const std::uint8_t*>(data), size);
  if (request == nullptr) return traits;
  traits.id = request->id();
  traits.timeout_ms = request->timeout_ms();
  if (size > kSmallRequest) {
    traits.cost = RequestCost::kUnbounded;
    return traits;
  }
  switch (request->body_type()) {
    case pr::RequestBody::KnnRequest: {
      // A raw window is resampled, normalized and encoded: never on the front end.
      const pr::KnnRequest* knn = request->body_as_KnnRequest();
      const bool window = knn != nullptr && knn->query_type() == pr::KnnQuery::WindowQuery;
      traits.cost = window ? RequestCost::kUnbounded : RequestCost::kMilliseconds;
      break;
    }
    case pr::RequestBody::ReclusterRequest:
      traits.cost = RequestCost::kUnbounded;
      break;
    default:
      break;
  }
  return traits;
}

RequestCost request_cost(const void* data, std::size_t size, const Limits& limits) {
  return classify_request(data, size, limits).cost;
}

HandledRequest refuse_request(std::uint64_t id, protocol::StatusCode status, const char* message,
                              Workspace& ws) {
  using namespace detail;
  fb::FlatBufferBuilder& b = ws.builder;
  b.Clear();
  std::snprintf(ws.message, sizeof ws.message, "%s", message);
  const auto text = b.CreateString(ws.message);
  b.Finish(pr::CreateResponse(b, id, status, text), protocol::kResponseIdentifier);
  HandledRequest refused;
  refused.data = b.GetBufferPointer();
  refused.size = b.GetSize();
  refused.status = status;
  return refused;
}

namespace detail {
namespace {

// The Info and top Tree replies are the same for every request of a load but for their id:
// built once into the workspace (with an id that is stored, not defaulted), then only the id is
// written per request (Info lists every clip: thousands of strings at 10^6 frames).
bool cached_reply(const ServedIndex& index, const Limits& limits, pr::RequestBody type,
                  std::uint64_t id, Workspace& ws, HandledRequest& handled) {
  std::vector<std::uint8_t>& reply =
      type == pr::RequestBody::TreeRequest ? ws.tree_reply : ws.info_reply;
  if (reply.empty()) {
    fb::FlatBufferBuilder& b = ws.builder;
    b.Clear();
    const Outcome outcome = type == pr::RequestBody::TreeRequest ? handle_tree(index, nullptr, ws)
                                                                 : handle_info(index, limits, ws);
    if (outcome.status != pr::StatusCode::Ok) return false;  // answered the usual way
    b.Finish(
        pr::CreateResponse(b, ~std::uint64_t{0}, pr::StatusCode::Ok, 0, outcome.type, outcome.body),
        protocol::kResponseIdentifier);
    reply.assign(b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
  }
  auto* response = fb::GetMutableRoot<fb::Table>(reply.data());
  fb::WriteScalar<std::uint64_t>(response->GetAddressOf(pr::Response::VT_ID), id);
  handled.data = reply.data();
  handled.size = reply.size();
  handled.status = pr::StatusCode::Ok;
  return true;
}

}  // namespace
}  // namespace detail

HandledRequest handle_request(const ServedIndex& index, const void* data, std::size_t size,
                              const Limits& limits, const RequestStats& stats, Workspace& ws) {
  using namespace detail;
  if (ws.prepared_for != index.load_id()) ws.prepare(index, limits);
  fb::FlatBufferBuilder& b = ws.builder;
  b.Clear();
  HandledRequest handled;
  std::uint64_t id = 0;
  Outcome outcome;
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  if (size > limits.max_message_bytes) {
    outcome = fail(ws, pr::StatusCode::Oversized, "request: %zu bytes, more than the limit %zu",
                   size, limits.max_message_bytes);
  } else {
    const pr::Request* request = verified_request(bytes, size);
    if (request == nullptr) {
      outcome = fail(ws, pr::StatusCode::Malformed,
                     "request: %zu bytes that are not a verifiable posetree request (PTQ1)", size);
    } else {
      id = request->id();
      handled.type = static_cast<int>(request->body_type());
      if (handled.type >= kRequestTypes) handled.type = 0;
      const pr::TreeRequest* tree = request->body_as_TreeRequest();
      const bool top_tree = request->body_type() == pr::RequestBody::TreeRequest &&
                            (tree == nullptr || tree->tree() == nullptr);
      if ((top_tree || request->body_type() == pr::RequestBody::InfoRequest) &&
          cached_reply(index, limits, request->body_type(), id, ws, handled))
        return handled;
      outcome = dispatch_safely(index, *request, limits, stats, ws);
    }
  }
  if (outcome.status != pr::StatusCode::Ok) {
    b.Clear();  // a handler may have built part of a body before failing
    const auto message = b.CreateString(ws.message);
    b.Finish(pr::CreateResponse(b, id, outcome.status, message), protocol::kResponseIdentifier);
  } else {
    b.Finish(pr::CreateResponse(b, id, pr::StatusCode::Ok, 0, outcome.type, outcome.body),
             protocol::kResponseIdentifier);
  }
  handled.data = b.GetBufferPointer();
  handled.size = b.GetSize();
  handled.status = outcome.status;
  return handled;
}

}  // namespace posetree::daemon
