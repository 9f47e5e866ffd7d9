// The broker's requests: those waiting for a replica with room (a bounded queue, each with the
// time it may wait), those a replica has (by the broker's tag), and each client's share of both.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <string>
#include <unordered_map>
#include <vector>

#include <zmq.hpp>

namespace posetree::broker {

struct PendingRequest {
  std::vector<zmq::message_t> envelope;  // the client's routing id, then any delimiters
  zmq::message_t payload;                // kept until answered: a lost replica's requests go again
  std::uint64_t id = 0;                  // the request's id (0 when unreadable), for our replies
  std::chrono::steady_clock::time_point arrival;
  std::chrono::steady_clock::time_point wait_until;  // queued past this: Unavailable
  std::chrono::steady_clock::time_point answer_by;   // while its client still listens
  std::chrono::steady_clock::time_point give_up;     // with a replica past this: forgotten
  std::string replica;                               // who has it (empty while queued)
  std::string client() const { return envelope.front().to_string(); }
};

class RequestTable {
 public:
  using Clock = std::chrono::steady_clock;

  RequestTable(std::size_t max_queued, unsigned max_per_client)
      : max_queued_(max_queued), max_per_client_(max_per_client) {}

  // Whether `client` may have one more request here.
  bool admits(const std::string& client) const;
  bool queue_full() const { return queue_.size() >= max_queued_; }
  // Counts the request as its client's and queues it (at the front: it waited before).
  void enqueue(PendingRequest request, bool front = false);
  bool has_queued() const { return !queue_.empty(); }
  PendingRequest take_queued();
  Clock::time_point next_wait_end() const;
  // Queued requests whose wait has ended (their client's share is released).
  std::vector<PendingRequest> take_waited_out(Clock::time_point now);

  // A request now with `replica` under `tag`.
  void sent(std::uint64_t tag, PendingRequest request);
  // The request answered under `tag` by `replica` (released); false for a tag not in flight
  // there (a late reply to a request given up or sent again).
  bool answered(std::uint64_t tag, const std::string& replica, PendingRequest& out);
  // Takes back every request `replica` has, oldest first (to queue them again).
  std::vector<PendingRequest> take_from(const std::string& replica);
  // Forgets requests a replica has had past their give-up time; returns whose they were.
  std::vector<PendingRequest> take_abandoned(Clock::time_point now);

  std::size_t queued() const { return queue_.size(); }
  std::size_t in_flight() const { return in_flight_.size(); }

 private:
  void release(const PendingRequest& request);

  std::size_t max_queued_;
  unsigned max_per_client_;
  std::deque<PendingRequest> queue_;
  std::unordered_map<std::uint64_t, PendingRequest> in_flight_;
  std::unordered_map<std::string, unsigned> per_client_;
};

}  // namespace posetree::broker
