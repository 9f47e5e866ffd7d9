#include "front_end.h"

#include <sys/socket.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "peer_socket.h"

namespace posetree::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using Event = RequestStats::Event;

// A client that stopped reading: nothing more for it until it reads again.
void drop_reply(FrontEnd& front, const std::string& peer) {
  front.peers.reply_dropped(peer, Clock::now());
  front.shared.stats.count(Event::kDroppedReply);
}

// Sends a reply to the client whose envelope is frames[0, count). A client that does not read
// its replies gets none until it does: its queue is bounded in bytes (ReplyBudget) and in
// messages (ZMQ_SNDHWM).
void reply(FrontEnd& front, zmq::message_t* envelope, std::size_t count, const void* data,
           std::size_t size) {
  const std::string peer = envelope[0].to_string();
  const std::shared_ptr<QueuedBytes>& queued = front.peers.queued(peer);
  const ReplyBudget::Verdict verdict = front.budget.judge(*queued, size);
  if (verdict != ReplyBudget::Verdict::kQueue) front.shared.stats.count(Event::kRefusedReplyBytes);
  if (verdict == ReplyBudget::Verdict::kDrop) {
    drop_reply(front, peer);
    return;
  }
  if (verdict == ReplyBudget::Verdict::kRefuse) {
    // Our own response, so its id is there to read.
    const std::uint64_t id = flatbuffers::GetRoot<protocol::Response>(data)->id();
    char why[160];
    std::snprintf(why, sizeof why,
                  "busy: the reply (%zu bytes) does not fit the daemon's budget of unsent "
                  "replies (--max-total-reply-bytes); retry later",
                  size);
    const HandledRequest refused = refuse_request(id, protocol::StatusCode::Busy, why, front.ws);
    front.shared.stats.count(Event::kBusy);
    data = refused.data;
    size = refused.size;
  }
  zmq::message_t payload = front.budget.message(queued, data, size);
  if (send_without_waiting(front.socket, envelope, count, payload))
    front.peers.reply_queued(peer);
  else
    drop_reply(front, peer);
}

// A client with a CURVE key (or a plain one whose address names it: from another machine, or a
// local process on ipc://) that has left its replies unread for --disconnect-unread-after is
// disconnected, and its key (its address) refused at handshakes for --ban-seconds: each of its
// requests, dropped or not, would wait its turn in ROUTER's fair queue ahead of every other
// client's. libzmq gives no way to close one ROUTER connection, so its socket is shut down
// (ZMQ_SRCFD) and libzmq closes it; once a connection, as its last requests still come after. A
// plain client over TCP loopback is only dropped: every local process shares its address.
void disconnect_if_unread(FrontEnd& front, const std::string& peer, zmq::message_t& request,
                          Clock::time_point now) {
  const Limits& limits = front.shared.limits;
  if (front.zap == nullptr || front.link || !(limits.disconnect_unread_seconds > 0)) return;
  if (front.peers.unread_for(peer, now) <
      std::chrono::duration<double>(limits.disconnect_unread_seconds))
    return;
  const char* user = zmq_msg_gets(request.handle(), "User-Id");
  if (user == nullptr || *user == '\0') return;  // without a key or address it would come back
  if (!front.peers.mark_disconnected(peer)) return;
  const int fd = sender_descriptor(request);
  if (fd >= 0) ::shutdown(fd, SHUT_RDWR);
  front.shared.stats.count(Event::kDisconnected);
  if (front.zap->banned(user, now)) return;  // logged with its first connection
  front.zap->ban(user, now + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(limits.ban_seconds)));
  const bool address = std::strncmp(user, kAddressUser, std::strlen(kAddressUser)) == 0;
  spdlog::warn(
      "disconnected client {} {}: its replies went unread for {} s; it is refused for {} s "
      "(--disconnect-unread-after, --ban-seconds)",
      address ? "address" : "key", address ? user + std::strlen(kAddressUser) : user,
      limits.disconnect_unread_seconds, limits.ban_seconds);
}

// With a list of client keys, a request must come from a key still on it: a key removed at a
// reload loses the connection it opened before.
bool sender_authorized(const FrontEnd& front, zmq::message_t& request) {
  if (!front.keys) return true;
  const char* user = zmq_msg_gets(request.handle(), "User-Id");
  return user != nullptr && front.keys->count(user) > 0;
}

void answer_here(FrontEnd& front, std::size_t count, Clock::time_point arrival) {
  const std::shared_ptr<const ServedIndex> index = std::atomic_load(&front.shared.index);
  const zmq::message_t& request = front.frames[count - 1];
  front.ws.deadline = Clock::time_point::max();
  const HandledRequest handled = handle_request(*index, request.data(), request.size(),
                                                front.shared.limits, front.shared.stats, front.ws);
  reply(front, front.frames.data(), count - 1, handled.data, handled.size);
  const double seconds = std::chrono::duration<double>(Clock::now() - arrival).count();
  front.shared.stats.record(handled.type, handled.status == protocol::StatusCode::Ok, seconds);
  if (handled.status != protocol::StatusCode::Ok)
    spdlog::debug("request type {} failed: {}", handled.type, front.ws.message);
}

void refuse_busy(FrontEnd& front, std::size_t count, std::uint64_t id, const char* why) {
  const HandledRequest refused = refuse_request(id, protocol::StatusCode::Busy, why, front.ws);
  reply(front, front.frames.data(), count - 1, refused.data, refused.size);
  front.shared.stats.count(Event::kBusy);
}

// The front end's share of the work. Requests that take microseconds are answered on the spot,
// two socket hops shorter. A KNN request (a stream's raw window too) is too while the pool is
// idle and nothing else waits (one client's KNN then costs no hand-over), and when no worker is
// free (it never queues behind seconds of Recluster); otherwise a free worker takes it.
// Recluster and long messages always go to the pool, so that the front end keeps answering the
// rest.
void take_request(FrontEnd& front, std::size_t count) {
  if (front.link && front.link->take(front.frames, count)) return;  // the broker's heartbeats
  if (count < 2) return;
  const Clock::time_point arrival = Clock::now();
  if (!sender_authorized(front, front.frames[count - 1])) {
    front.shared.stats.count(Event::kRefusedAuth);
    return;
  }
  const std::string peer = front.frames[0].to_string();
  // A client with as many replies unread as ZeroMQ queues for it (SNDHWM) gets no more work done:
  // its reply could not be queued, and a peer that floods without reading then costs a receive
  // per request, not a query.
  const Limits& limits = front.shared.limits;
  const bool unread = front.peers.queued(peer)->replies.load(std::memory_order_relaxed) >=
                      static_cast<std::int32_t>(limits.max_queued_replies);
  if (unread || front.peers.stalled(peer, arrival)) {
    front.shared.stats.count(Event::kDroppedReply);  // its reply could not be queued either
    if (unread) front.peers.replies_unread(peer, arrival);
    disconnect_if_unread(front, peer, front.frames[count - 1], arrival);
    return;
  }
  // Its replies fill the kernel's buffers, not ZeroMQ's queue: a flood of small requests would
  // otherwise be answered until megabytes of replies sit there. (A replica's one connection is
  // the broker's, shared by every client: its backlog says nothing of this one.)
  if (!front.link && limits.max_unacked_reply_bytes > 0 &&
      unacknowledged_bytes(front.frames[count - 1]) >= limits.max_unacked_reply_bytes) {
    drop_reply(front, peer);
    disconnect_if_unread(front, peer, front.frames[count - 1], arrival);
    return;
  }
  const zmq::message_t& request = front.frames[count - 1];
  const RequestTraits traits = classify_request(request.data(), request.size(), limits);
  // Asked only for a KNN: ZMQ_EVENTS costs two system calls.
  const auto others_wait = [&] {
    return (front.socket.get(zmq::sockopt::events) & ZMQ_POLLIN) != 0;
  };
  const bool knn_here = traits.cost == RequestCost::kMilliseconds &&
                        ((front.pool.idle() && !others_wait()) || !front.pool.has_idle_worker());
  if (traits.cost == RequestCost::kMicroseconds || knn_here) {
    answer_here(front, count, arrival);
    return;
  }
  if (!front.peers.admit(peer, limits.max_in_flight_per_client)) {
    refuse_busy(front, count, traits.id,
                "busy: this client already has its share of requests "
                "queued or being answered; retry later");
    return;
  }
  WorkerPool::Job job;
  job.arrival = arrival;
  job.deadline = traits.timeout_ms > 0 ? arrival + std::chrono::milliseconds(traits.timeout_ms)
                                       : Clock::time_point::max();
  for (std::size_t f = 0; f < count; ++f) job.frames.push_back(std::move(front.frames[f]));
  if (!front.pool.submit(job, limits.max_queued)) {
    for (std::size_t f = 0; f < count; ++f) front.frames[f] = std::move(job.frames[f]);
    front.peers.finished(peer);
    refuse_busy(front, count, traits.id,
                "busy: every worker is busy and the queue is full; "
                "retry later");
  }
}

}  // namespace

// Takes the requests waiting, a batch at most, before polling again, and stops early for a
// worker's reply. Each message dropped unread of a flood must cost no system call (ZMQ_EVENTS
// costs two), or a client's request waits behind a thousand of them: the receive says when none
// is left, and the back end is asked only while a worker has work, every 8th message.
void take_requests(FrontEnd& front) {
  constexpr int kBatch = 64;
  constexpr int kBackendEvery = 8;
  for (int i = 0; i < kBatch; ++i) {
    const std::size_t count = try_receive_message(front.socket, front.frames);
    if (count == 0) return;
    take_request(front, count);
    if (i % kBackendEvery == kBackendEvery - 1 && !front.pool.idle() &&
        (front.pool.backend().get(zmq::sockopt::events) & ZMQ_POLLIN) != 0)
      return;
  }
}

void take_worker_message(FrontEnd& front) {
  std::vector<zmq::message_t> answer;
  std::vector<WorkerPool::Job> expired;
  const bool answered = front.pool.receive(answer, expired);
  for (const WorkerPool::Job& job : expired) {
    front.peers.finished(job.frames[0].to_string());
    front.shared.stats.count(Event::kExpired);
  }
  if (!answered) return;
  front.peers.finished(answer[0].to_string());
  const zmq::message_t& response = answer.back();
  reply(front, answer.data(), answer.size() - 1, response.data(), response.size());
}

}  // namespace posetree::daemon
