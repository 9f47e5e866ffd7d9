#include "posetree/client/client.h"

#include <algorithm>
#include <chrono>

#include <zmq.hpp>

namespace posetree::client {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;

const char* status_name(pr::StatusCode status) {
  const char* name = pr::EnumNameStatusCode(status);
  return name[0] != '\0' ? name : "UnknownStatus";
}

Reply Reply::failure(std::string message) {
  Reply r;
  r.transport_error_ = std::move(message);
  return r;
}

Reply Reply::from_bytes(std::vector<std::uint8_t> bytes) {
  Reply r;
  r.bytes_ = std::move(bytes);
  fb::Verifier verifier(r.bytes_.data(), r.bytes_.size());
  if (r.bytes_.size() < 8 || !fb::BufferHasIdentifier(r.bytes_.data(), pr::kResponseIdentifier) ||
      !verifier.VerifyBuffer<pr::Response>(pr::kResponseIdentifier)) {
    r.transport_error_ = "the reply (" + std::to_string(r.bytes_.size()) +
                         " bytes) is not a verifiable posetree response";
    return r;
  }
  r.response_ = fb::GetRoot<pr::Response>(r.bytes_.data());
  return r;
}

pr::StatusCode Reply::status() const {
  return response_ ? response_->status() : pr::StatusCode::Internal;
}

std::string Reply::error() const {
  if (response_ == nullptr) return transport_error_;
  if (response_->status() == pr::StatusCode::Ok) return {};
  std::string text = status_name(response_->status());
  if (response_->message()) text += ": " + response_->message()->str();
  return text;
}

namespace {

// Each attempt's share of a call's timeout.
int attempt_ms(int timeout_ms, int attempts) {
  return std::max(timeout_ms, 0) / std::max(attempts, 1);
}

}  // namespace

Client::Client(const std::string& endpoint, int timeout_ms, std::optional<CurveClientKeys> curve)
    : context_(std::make_unique<zmq::context_t>(1)),
      builder_(std::make_unique<fb::FlatBufferBuilder>(1024)),
      endpoint_(endpoint),
      curve_(std::move(curve)),
      timeout_ms_(timeout_ms) {
  reconnect();
}

Client::~Client() = default;

void Client::reconnect() {
  socket_.reset();  // linger 0: whatever the old socket still held is dropped, never sent later
  socket_ = std::make_unique<zmq::socket_t>(*context_, zmq::socket_type::dealer);
  socket_->set(zmq::sockopt::linger, 0);
  // Queue only to a live connection, and wait at most the timeout for one: a request is never
  // parked to run when a daemon that was down comes back.
  socket_->set(zmq::sockopt::immediate, 1);
  socket_->set(zmq::sockopt::sndtimeo, attempt_ms(timeout_ms_, attempts_));
  if (curve_) use_curve_client_keys(*socket_, *curve_);
  socket_->connect(endpoint_);
}

Reply Client::call(pr::RequestBody type, fb::Offset<void> body) {
  const std::uint64_t id = finish(type, body);
  return send_raw(builder_->GetBufferPointer(), builder_->GetSize(), id);
}

std::uint64_t Client::finish(pr::RequestBody type, fb::Offset<void> body) {
  const std::uint64_t id = next_id_++;
  fb::FlatBufferBuilder& b = *builder_;
  pr::RequestBuilder request(b);
  request.add_id(id);
  request.add_version(pr::kProtocolVersion);
  request.add_body_type(type);
  request.add_body(body);
  // What one attempt waits: work for an attempt already given up is dropped where it waits.
  request.add_timeout_ms(static_cast<std::uint32_t>(attempt_ms(timeout_ms_, attempts_)));
  b.Finish(request.Finish(), pr::kRequestIdentifier);
  return id;
}

void Client::set_attempts(int attempts) {
  attempts_ = std::max(attempts, 1);
  reconnect();  // the send timeout is one attempt's
}

Reply Client::send_raw(const void* data, std::size_t size, std::uint64_t expect_id) {
  const int wait_ms = attempt_ms(timeout_ms_, attempts_);
  Reply reply = attempt(data, size, expect_id, wait_ms);
  for (int again = 1; again < attempts_ && reply.response() == nullptr; ++again) {
    ++retries_;
    reply = attempt(data, size, expect_id, wait_ms);
  }
  return reply;
}

Reply Client::attempt(const void* data, std::size_t size, std::uint64_t expect_id, int wait_ms) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::milliseconds(wait_ms);
  try {
    // The empty frame makes the envelope a REQ socket's, so the daemon treats both alike.
    if (!socket_->send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore) ||
        !socket_->send(zmq::const_buffer(data, size), zmq::send_flags::none)) {
      reconnect();
      // A refused CURVE handshake looks the same: the connection never completes.
      return Reply::failure("no daemon reachable at " + endpoint_ + " within " +
                            std::to_string(wait_ms) + " ms (the request was not sent" +
                            (curve_ ? "; or the daemon refused this client's CURVE key)"
                                    : "; or the daemon requires CURVE keys)"));
    }
  } catch (const zmq::error_t& e) {
    reconnect();
    return Reply::failure(std::string("send failed: ") + e.what());
  }
  Reply reply = exchange(expect_id, deadline, wait_ms);
  // Lazy Pirate: after a timeout the socket is replaced, so a late reply to this request can
  // never be taken for the answer to the next one.
  if (reply.response() == nullptr) reconnect();
  return reply;
}

Reply Client::exchange(std::uint64_t id, std::chrono::steady_clock::time_point deadline,
                       int wait_ms) {
  try {
    if (std::optional<Reply> reply = receive(id, deadline)) return std::move(*reply);
  } catch (const zmq::error_t& e) {
    return Reply::failure(std::string("receive failed: ") + e.what());
  }
  return Reply::failure(
      "no reply within " + std::to_string(wait_ms) + " ms" +
      (attempts_ > 1 ? " (each of " + std::to_string(attempts_) + " attempts)" : std::string()));
}

std::optional<Reply> Client::receive(std::uint64_t id,
                                     std::chrono::steady_clock::time_point deadline) {
  using Clock = std::chrono::steady_clock;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    zmq::pollitem_t item{socket_->handle(), 0, ZMQ_POLLIN, 0};
    zmq::poll(&item, 1, std::max(left, std::chrono::milliseconds(0)));  // at least one look
    if (!(item.revents & ZMQ_POLLIN)) {
      if (left.count() <= 0) break;
      continue;
    }
    // A reply is [empty, payload]; anything else is skipped.
    zmq::message_t frame;
    std::vector<zmq::message_t> frames;
    bool more = true;
    while (more) {
      if (!socket_->recv(frame, zmq::recv_flags::none)) break;
      more = frame.more();
      frames.emplace_back(std::move(frame));
    }
    if (frames.empty()) continue;
    const zmq::message_t& payload = frames.back();
    const auto* bytes = static_cast<const std::uint8_t*>(payload.data());
    Reply reply = Reply::from_bytes(std::vector<std::uint8_t>(bytes, bytes + payload.size()));
    // Replies to unreadable requests carry id 0. Only one request is ever outstanding on this
    // socket (it is replaced after a timeout), so such a reply answers this one; with
    // kAnyReply, the caller that keeps several outstanding tells.
    if (id != kAnyReply && reply.response() != nullptr && reply.response()->id() != id &&
        reply.response()->id() != 0)
      continue;
    return reply;
  }
  return std::nullopt;
}

bool Client::send_built() {
  try {
    if (socket_->send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore) &&
        socket_->send(zmq::const_buffer(builder_->GetBufferPointer(), builder_->GetSize()),
                      zmq::send_flags::none))
      return true;
  } catch (const zmq::error_t&) {
  }
  reconnect();
  return false;
}

std::optional<Reply> Client::take_reply(std::uint64_t id, int wait_ms) {
  try {
    return receive(id, std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms));
  } catch (const zmq::error_t& e) {
    reconnect();
    return Reply::failure(std::string("receive failed: ") + e.what());
  }
}

Reply Client::info() {
  builder_->Clear();
  return call(pr::RequestBody::InfoRequest, pr::CreateInfoRequest(*builder_).Union());
}

namespace {

const pr::TreeRef* ref_or_null(const std::optional<pr::TreeRef>& tree) {
  return tree ? &*tree : nullptr;
}

fb::Offset<pr::Filter> filter_or_null(fb::FlatBufferBuilder& b, const FrameFilter& f) {
  if (f.empty()) return 0;
  const auto include = b.CreateVectorOfStrings(f.include_tags);
  const auto exclude = b.CreateVectorOfStrings(f.exclude_tags);
  const auto ranges = b.CreateVectorOfStructs(f.excluded_ranges);
  return pr::CreateFilter(b, include, exclude, ranges, f.mirroring);
}

}  // namespace

Reply Client::tree(const std::optional<pr::TreeRef>& tree) {
  builder_->Clear();
  return call(pr::RequestBody::TreeRequest,
              pr::CreateTreeRequest(*builder_, ref_or_null(tree)).Union());
}

Reply Client::center(std::int32_t exemplar, const std::optional<pr::TreeRef>& tree) {
  builder_->Clear();
  return call(pr::RequestBody::CenterViewRequest,
              pr::CreateCenterViewRequest(*builder_, exemplar, ref_or_null(tree)).Union());
}

Reply Client::region(const std::vector<std::int32_t>& nodes, std::uint32_t min_length,
                     std::uint32_t limit, const std::optional<pr::TreeRef>& tree,
                     const FrameFilter& filter) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto list = b.CreateVector(nodes);
  const auto f = filter_or_null(b, filter);
  return call(pr::RequestBody::RegionRequest,
              pr::CreateRegionRequest(b, list, min_length, limit, ref_or_null(tree), f).Union());
}

namespace {

fb::Offset<pr::KnnRequest> knn_request(fb::FlatBufferBuilder& b, pr::KnnQuery type,
                                       fb::Offset<void> query, const KnnOptions& o) {
  const auto nodes = o.region_nodes.empty() ? 0 : b.CreateVector(o.region_nodes);
  const auto motions = o.motions.empty() ? 0 : b.CreateVectorOfStructs(o.motions);
  const auto filter = filter_or_null(b, o.filter);
  return pr::CreateKnnRequest(b, type, query, o.k, o.scope, nodes, motions, o.min_gap, o.exact,
                              ref_or_null(o.region_tree), filter);
}

}  // namespace

Reply Client::knn_frame(pr::FrameRef frame, const KnnOptions& options) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto query = pr::CreateFrameQuery(b, &frame).Union();
  return call(pr::RequestBody::KnnRequest,
              knn_request(b, pr::KnnQuery::FrameQuery, query, options).Union());
}

Reply Client::knn_code(const std::vector<float>& code, const KnnOptions& options) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto query = pr::CreateCodeQuery(b, b.CreateVector(code)).Union();
  return call(pr::RequestBody::KnnRequest,
              knn_request(b, pr::KnnQuery::CodeQuery, query, options).Union());
}

namespace {

// A WindowQuery of `floats` positions, with the source skeleton's joints where it has them.
fb::Offset<void> window_query(fb::FlatBufferBuilder& b, const float* positions, std::size_t floats,
                              float fps, const SourceSkeleton& skeleton) {
  const auto values = b.CreateVector(positions, floats);
  if (skeleton.empty()) return pr::CreateWindowQuery(b, values, fps).Union();
  const auto names = b.CreateVectorOfStrings(skeleton.joint_names);
  const auto parents = b.CreateVector(skeleton.joint_parents);
  const auto rest = skeleton.rest.empty() ? 0 : b.CreateVector(skeleton.rest);
  return pr::CreateWindowQuery(b, values, fps, names, parents, rest).Union();
}

}  // namespace

std::uint64_t Client::send_knn_window(const float* positions, std::size_t floats, float fps,
                                      const KnnOptions& options, const SourceSkeleton& skeleton) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto query = window_query(b, positions, floats, fps, skeleton);
  const std::uint64_t id =
      finish(pr::RequestBody::KnnRequest,
             knn_request(b, pr::KnnQuery::WindowQuery, query, options).Union());
  return send_built() ? id : 0;
}

Reply Client::knn_window(const std::vector<float>& positions, float fps, const KnnOptions& options,
                         const SourceSkeleton& skeleton) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto query = window_query(b, positions.data(), positions.size(), fps, skeleton);
  return call(pr::RequestBody::KnnRequest,
              knn_request(b, pr::KnnQuery::WindowQuery, query, options).Union());
}

namespace {

fb::Offset<pr::ReclusterRequest> recluster_request(
    fb::FlatBufferBuilder& b, fb::Offset<fb::Vector<const pr::FrameRef*>> motions,
    fb::Offset<fb::Vector<std::int32_t>> nodes, const ReclusterOptions& o) {
  const auto filter = filter_or_null(b, o.filter);  // before the table starts
  pr::ReclusterRequestBuilder r(b);
  r.add_filter(filter);
  r.add_motions(motions);
  r.add_region_nodes(nodes);
  r.add_min_length(o.min_length);
  r.add_preference_factor(o.preference_factor);
  if (o.preference) r.add_preference(*o.preference);
  r.add_damping(o.damping);
  r.add_max_iter(o.max_iter);
  r.add_convergence_iter(o.convergence_iter);
  if (o.region_tree) r.add_region_tree(&*o.region_tree);
  return r.Finish();
}

}  // namespace

Reply Client::recluster_motions(const std::vector<pr::FrameRef>& motions,
                                const ReclusterOptions& options) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto list = b.CreateVectorOfStructs(motions);
  return call(pr::RequestBody::ReclusterRequest, recluster_request(b, list, 0, options).Union());
}

Reply Client::recluster_region(const std::vector<std::int32_t>& nodes,
                               const ReclusterOptions& options) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto list = b.CreateVector(nodes);
  return call(pr::RequestBody::ReclusterRequest, recluster_request(b, 0, list, options).Union());
}

Reply Client::poses(const std::vector<pr::FrameRef>& frames) {
  fb::FlatBufferBuilder& b = *builder_;
  b.Clear();
  const auto list = b.CreateVectorOfStructs(frames);
  return call(pr::RequestBody::PosesRequest, pr::CreatePosesRequest(b, list).Union());
}

Reply Client::clip(std::uint32_t clip, std::uint32_t start, std::uint32_t count) {
  builder_->Clear();
  return call(pr::RequestBody::ClipRequest,
              pr::CreateClipRequest(*builder_, clip, start, count).Union());
}

Reply Client::stats() {
  builder_->Clear();
  return call(pr::RequestBody::StatsRequest, pr::CreateStatsRequest(*builder_).Union());
}

}  // namespace posetree::client
