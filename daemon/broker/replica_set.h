// The broker's replicas: who registered, which build they serve, how many requests each has and
// may take, and when each is due to be heard from again (Paranoid Pirate's liveness).
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "replica_protocol.h"

namespace posetree::broker {

class ReplicaSet {
 public:
  using Clock = std::chrono::steady_clock;

  struct Replica {
    std::string id;  // its routing id on the back end
    std::string build;
    unsigned capacity = 1;
    unsigned in_flight = 0;
    Clock::time_point expires;
    Clock::time_point last_used;
  };

  // A build is a replica's index identity: "BUILD_ID/DIGEST" (the digest covers every section's
  // checksum). `pinned_build`: the only one accepted, whole or its build id alone (empty: the
  // first replica's, until the set empties).
  ReplicaSet(std::string pinned_build, Clock::duration expiry);

  // A READY from `id`: an empty string when registered, else why it is refused. A registered
  // replica that announces another build is removed (the caller re-sends its requests).
  std::string admit(const std::string& id, const daemon::replica::Control& ready,
                    Clock::time_point now);
  // Anything from `id` says it is alive; false when no such replica is registered.
  bool heard(const std::string& id, Clock::time_point now);
  // The replica that should take the next request: the one with the most room, the least
  // recently used among equals; null when every one is full (or there is none).
  Replica* pick();
  void started(Replica& replica, Clock::time_point now);
  void finished(const std::string& id);
  bool remove(const std::string& id);
  // Removes every replica silent past its expiry and returns their ids.
  std::vector<std::string> expire(Clock::time_point now);
  // When the next replica's silence runs out (max() when there is none).
  Clock::time_point next_expiry() const;

  const std::vector<Replica>& replicas() const { return replicas_; }
  const std::string& build() const { return build_; }
  Clock::duration expiry() const { return expiry_; }

 private:
  Replica* find(const std::string& id);

  std::string pinned_;
  std::string build_;  // the set's build: pinned, or the first replica's while any is registered
  Clock::duration expiry_;
  std::vector<Replica> replicas_;  // a few: scans beat any index here
};

// A routing id as hex, for logs.
std::string hex_id(const std::string& id);

}  // namespace posetree::broker
