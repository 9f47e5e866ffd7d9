// Per-client bookkeeping of the front end: requests a client has with the workers, the bytes of
// its unsent replies, and whether it stopped reading them (then its requests are dropped
// unanswered for a while, doubling).
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <unordered_map>

#include "reply_budget.h"

namespace posetree::daemon {

class PeerTable {
 public:
  using Clock = std::chrono::steady_clock;

  // True while `peer`'s last reply could not be queued: answering it would only be dropped again.
  bool stalled(const std::string& peer, Clock::time_point now) const;
  // A reply to `peer` was dropped (its queue of unread replies is full): stall it, backing off.
  void reply_dropped(const std::string& peer, Clock::time_point now);
  // A reply to `peer` was queued: it reads again.
  void reply_queued(const std::string& peer);
  // `peer` has as many replies unread as may queue: its requests are dropped unanswered.
  void replies_unread(const std::string& peer, Clock::time_point now);
  // How long `peer`'s replies have been dropped or left unread without one queued since (zero if
  // it reads).
  Clock::duration unread_for(const std::string& peer, Clock::time_point now) const;
  // Marks `peer`'s connection as shut down; false if it was already (its last requests still
  // arrive after it).
  bool mark_disconnected(const std::string& peer);
  // Counts one more of `peer`'s requests with the workers; false (and nothing counted) at `limit`.
  bool admit(const std::string& peer, unsigned limit);
  // One of `peer`'s requests with the workers is done (answered or dropped).
  void finished(const std::string& peer);
  // The count of `peer`'s unsent reply bytes (its replies hold it too).
  const std::shared_ptr<QueuedBytes>& queued(const std::string& peer);
  // Forgets clients with nothing in flight, queued or stalled, so that churn does not grow it.
  void sweep(Clock::time_point now);
  std::size_t size() const { return peers_.size(); }

 private:
  struct Peer {
    unsigned in_flight = 0;
    Clock::time_point stalled_until{};
    Clock::duration backoff{};
    Clock::time_point
        unread_since{};  // the first reply dropped or left unread since one was queued
    bool disconnected = false;
    std::shared_ptr<QueuedBytes> queued = std::make_shared<QueuedBytes>();
  };
  std::unordered_map<std::string, Peer> peers_;
};

}  // namespace posetree::daemon
