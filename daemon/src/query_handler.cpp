#include "posetree/daemon/query_handler.h"

#include <algorithm>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include "handlers.h"
#include "posetree/protocol/verified_request.h"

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

}  // namespace
}  // namespace detail

RequestTraits classify_request(const void* data, std::size_t size, const Limits& limits) {
  using namespace detail;
  constexpr std::size_t kSmallRequest = 64 * 1024;
  RequestTraits traits;
  if (size > limits.max_message_bytes) return traits;  // refused unread
  thread_local std::vector<std::uint64_t> copy;
  const pr::Request* request = protocol::verified_request(data, size, copy);
  if (request == nullptr) return traits;
  traits.id = request->id();
  traits.timeout_ms = request->timeout_ms();
  if (size > kSmallRequest) {
    traits.cost = RequestCost::kUnbounded;
    return traits;
  }
  switch (request->body_type()) {
    case pr::RequestBody::KnnRequest:
      // A raw window under 64 KiB costs a KNN's order: it is at most max_window_frames at the
      // index's rate, and only the centre frame's segment is encoded.
      traits.cost = RequestCost::kMilliseconds;
      break;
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
  if (size > limits.max_message_bytes) {
    outcome = fail(ws, pr::StatusCode::Oversized, "request: %zu bytes, more than the limit %zu",
                   size, limits.max_message_bytes);
  } else {
    const pr::Request* request = protocol::verified_request(data, size, ws.aligned_request);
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
