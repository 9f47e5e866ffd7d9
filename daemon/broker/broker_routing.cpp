#include "broker_routing.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "posetree/protocol/protocol.h"
#include "posetree/protocol/verified_request.h"
#include "replica_protocol.h"

namespace posetree::broker {
namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
namespace rp = posetree::daemon::replica;
using std::chrono::milliseconds;

std::int64_t ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration_cast<milliseconds>(b - a).count();
}

// Sends our own error reply (Busy, Unavailable) to the client of `envelope`.
void answer_error(Broker& b, std::vector<zmq::message_t>& envelope, std::uint64_t id,
                  pr::StatusCode status, const std::string& why) {
  b.builder.Clear();
  const auto text = b.builder.CreateString(why);
  b.builder.Finish(pr::CreateResponse(b.builder, id, status, text), pr::kResponseIdentifier);
  zmq::message_t payload(b.builder.GetBufferPointer(), b.builder.GetSize());
  if (!daemon::send_without_waiting(b.frontend, envelope.data(), envelope.size(), payload))
    b.counts.dropped_replies++;
}

// Sends `request` to a replica with room; false when none has any.
bool send_to_replica(Broker& b, PendingRequest& request, Clock::time_point now);

// Queued requests go to replicas while any has room.
void drain(Broker& b, Clock::time_point now) {
  while (b.requests.has_queued()) {
    PendingRequest next = b.requests.take_queued();
    if (!send_to_replica(b, next, now)) {
      b.requests.enqueue(std::move(next), true);
      return;
    }
  }
}

// A replica is gone: what it had goes to the others (every request is a read, so a repeat is
// harmless), oldest first.
void drop_replica(Broker& b, const std::string& id, const std::string& why, Clock::time_point now) {
  b.replicas.remove(id);
  std::vector<PendingRequest> taken = b.requests.take_from(id);
  spdlog::warn("dropped replica {}: {} ({} left, {} requests sent again)", hex_id(id), why,
               b.replicas.replicas().size(), taken.size());
  b.counts.resent += taken.size();
  // A fresh wait for a replica with room, within what the client still waits.
  const auto wait = now + milliseconds(b.options.queue_timeout_ms);
  for (auto it = taken.rbegin(); it != taken.rend(); ++it) {
    it->wait_until = std::min(wait, it->answer_by);
    b.requests.enqueue(std::move(*it), true);
  }
  drain(b, now);
}

bool send_to_replica(Broker& b, PendingRequest& request, Clock::time_point now) {
  for (;;) {
    ReplicaSet::Replica* replica = b.replicas.pick();
    if (replica == nullptr) return false;
    const std::uint64_t tag = b.next_tag++;
    // [replica, client, tag, delimiters..., request]: the replica answers with the same envelope.
    std::array<zmq::message_t, kMaxClientFrames + 2> parts;
    parts[0].rebuild(replica->id.data(), replica->id.size());
    parts[1].copy(request.envelope[0]);
    parts[2].rebuild(&tag, sizeof tag);
    for (std::size_t f = 1; f < request.envelope.size(); ++f)
      parts[f + 2].copy(request.envelope[f]);
    zmq::message_t payload;
    payload.copy(request.payload);  // shares the bytes; the original stays for a resend
    if (daemon::send_without_waiting(b.backend, parts.data(), request.envelope.size() + 2,
                                     payload)) {
      b.replicas.started(*replica, now);
      request.replica = replica->id;
      b.requests.sent(tag, std::move(request));
      return true;
    }
    const std::string gone = replica->id;  // disconnected (or not reading): try the next
    drop_replica(b, gone, "its connection is gone", now);
  }
}

// A message from a key still on `keys` (null: any), so that a key removed at SIGHUP loses the
// connection it opened before.
bool sender_authorized(const std::shared_ptr<const daemon::KeySet>& keys, zmq::message_t& message) {
  if (!keys) return true;
  const char* user = zmq_msg_gets(message.handle(), "User-Id");
  return user != nullptr && keys->count(user) > 0;
}

// The request's id and the client's timeout, when it is a verifiable request (else the replica
// answers Malformed with the field at fault, and ours use id 0).
void read_request(const zmq::message_t& payload, std::uint64_t& id, std::uint32_t& timeout_ms) {
  thread_local std::vector<std::uint64_t> copy;
  const pr::Request* request = pr::verified_request(payload.data(), payload.size(), copy);
  if (request == nullptr) return;
  id = request->id();
  timeout_ms = request->timeout_ms();
}

// A one-frame message from a replica: READY or a heartbeat.
void take_control(Broker& b, const std::string& id, const zmq::message_t& frame,
                  Clock::time_point now) {
  const auto reply = [&](const rp::Control& control) {
    const std::string bytes = rp::encode(control);
    zmq::message_t to(id.data(), id.size()), body(bytes.data(), bytes.size());
    if (!daemon::send_without_waiting(b.backend, &to, 1, body)) b.counts.dropped_replies++;
  };
  Result<rp::Control> control = rp::decode(frame.data(), frame.size());
  if (!control) {
    b.counts.malformed_replica++;
    spdlog::warn("back end peer {}: {}", hex_id(id), control.error().message);
    reply({rp::Command::kRefused, 0, 0, "unreadable control message: " + control.error().message});
    return;
  }
  if (control.value().command == rp::Command::kReady) {
    const bool known = b.replicas.heard(id, now);
    const std::string refusal = b.replicas.admit(id, control.value(), now);
    if (!refusal.empty()) {
      b.counts.refused_replicas++;
      spdlog::error("refused replica {}: {}", hex_id(id), refusal);
      if (known) drop_replica(b, id, "it changed build", now);
      reply({rp::Command::kRefused, 0, 0, refusal});
      return;
    }
    spdlog::info("replica {} registered: build {}, capacity {} ({} replicas)", hex_id(id),
                 control.value().text, control.value().capacity, b.replicas.replicas().size());
    reply({rp::Command::kAccepted, 0, 0, {}});
    drain(b, now);  // work that waited for a replica
    return;
  }
  if (control.value().command == rp::Command::kHeartbeat) {
    if (!b.replicas.heard(id, now)) reply({rp::Command::kUnknown, 0, 0, {}});
    return;
  }
  b.counts.malformed_replica++;
  spdlog::warn("back end peer {}: a broker's command from a replica", hex_id(id));
}

}  // namespace

void take_client_request(Broker& b) {
  const std::size_t count = daemon::receive_message(b.frontend, b.frames);
  if (count < 2 || count > kMaxClientFrames) {
    b.counts.malformed_client++;
    return;
  }
  if (!sender_authorized(b.keys, b.frames[count - 1])) {
    b.counts.refused_auth++;
    return;
  }
  const Clock::time_point now = Clock::now();
  PendingRequest request;
  for (std::size_t f = 0; f + 1 < count; ++f) request.envelope.push_back(std::move(b.frames[f]));
  request.payload = std::move(b.frames[count - 1]);
  std::uint32_t timeout_ms = 0;
  read_request(request.payload, request.id, timeout_ms);
  b.counts.requests++;
  // It waits for a replica as long as the broker allows, and less than its client waits, so
  // that the Unavailable reply comes while the client still listens.
  const std::int64_t queue_ms = b.options.queue_timeout_ms;
  const std::int64_t client_ms = timeout_ms > 0 ? timeout_ms : b.options.request_timeout_ms;
  request.arrival = now;
  request.answer_by = now + milliseconds(client_ms - client_ms / 10);
  request.wait_until = std::min(now + milliseconds(queue_ms), request.answer_by);
  request.give_up = now + milliseconds(client_ms) + std::chrono::seconds(1);
  if (!b.requests.admits(request.client())) {
    b.counts.busy++;
    answer_error(b, request.envelope, request.id, pr::StatusCode::Busy,
                 "busy: this client already has its share of requests with the broker "
                 "(--max-in-flight-per-client); retry later");
    return;
  }
  if (!b.requests.has_queued() && send_to_replica(b, request, now)) return;
  if (b.requests.queue_full()) {
    b.counts.busy++;
    answer_error(b, request.envelope, request.id, pr::StatusCode::Busy,
                 "busy: every replica is busy and the broker's queue is full; retry later");
    return;
  }
  b.requests.enqueue(std::move(request));
}

void take_replica_message(Broker& b) {
  const std::size_t count = daemon::receive_message(b.backend, b.frames);
  if (count < 2) return;
  if (!sender_authorized(b.replica_keys, b.frames[count - 1])) {
    b.counts.refused_auth++;
    return;
  }
  const Clock::time_point now = Clock::now();
  const std::string id = b.frames[0].to_string();
  if (count == 2) {
    take_control(b, id, b.frames[1], now);
    return;
  }
  if (!b.replicas.heard(id, now)) {
    b.counts.late_replies++;  // a replica dropped for silence: its requests went elsewhere
    return;                   // (its next heartbeat is told to register again)
  }
  std::uint64_t tag = 0;
  if (count < 4 || count > kMaxClientFrames + 2 || b.frames[2].size() != sizeof tag) {
    b.counts.malformed_replica++;
    return;
  }
  std::memcpy(&tag, b.frames[2].data(), sizeof tag);
  PendingRequest request;
  if (!b.requests.answered(tag, id, request)) {
    b.counts.late_replies++;
    return;
  }
  b.replicas.finished(id);
  b.counts.answered++;
  // The client's envelope as it came: [client, delimiters...], then the response.
  b.frames[2] = std::move(b.frames[1]);
  if (!daemon::send_without_waiting(b.frontend, &b.frames[2], count - 3, b.frames[count - 1]))
    b.counts.dropped_replies++;
  drain(b, now);
}

void keep_time(Broker& b, Clock::time_point now) {
  if (now >= b.next_heartbeat) {
    b.next_heartbeat = now + milliseconds(b.options.heartbeat_ms);
    const std::string beat = rp::encode({rp::Command::kHeartbeat, 0, 0, {}});
    std::vector<std::string> gone;
    for (const ReplicaSet::Replica& r : b.replicas.replicas()) {
      zmq::message_t to(r.id.data(), r.id.size()), body(beat.data(), beat.size());
      if (!daemon::send_without_waiting(b.backend, &to, 1, body)) gone.push_back(r.id);
    }
    for (const std::string& id : gone) drop_replica(b, id, "its connection is gone", now);
  }
  const auto silence = b.replicas.expiry();
  for (const ReplicaSet::Replica& r : b.replicas.replicas()) {
    if (r.expires > now) continue;
    const std::string id = r.id;
    drop_replica(b, id,
                 "no heartbeat for " + std::to_string(ms_between(r.expires - silence, now)) + " ms",
                 now);
    break;  // the list changed; the next loop takes the next one
  }
  for (PendingRequest& r : b.requests.take_waited_out(now)) {
    b.counts.unavailable++;
    answer_error(b, r.envelope, r.id, pr::StatusCode::Unavailable,
                 "unavailable: no replica took the request within " +
                     std::to_string(ms_between(r.arrival, now)) + " ms (" +
                     std::to_string(b.replicas.replicas().size()) + " registered); retry later");
  }
  for (const PendingRequest& r : b.requests.take_abandoned(now)) {
    b.replicas.finished(r.replica);
    b.counts.abandoned++;
  }
}

std::chrono::milliseconds poll_wait(const Broker& b, Clock::time_point now) {
  Clock::time_point next = std::min(b.next_heartbeat, b.replicas.next_expiry());
  // Queued or lost work is looked at every 10 ms.
  if (b.requests.queued() > 0 || b.requests.in_flight() > 0)
    next = std::min(next, now + milliseconds(10));
  return std::clamp(std::chrono::duration_cast<milliseconds>(next - now), milliseconds(0),
                    milliseconds(b.options.heartbeat_ms));
}

}  // namespace posetree::broker
