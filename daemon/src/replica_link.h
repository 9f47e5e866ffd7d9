// posetreed as one replica of a set behind posetree-broker: its front end is a DEALER that
// connects out to the broker's back end, says READY (its index's build id and how many requests
// it takes at once) and trades heartbeats with the broker (the ZeroMQ guide's Paranoid Pirate
// worker). Requests and replies then pass on that socket as they would on the daemon's ROUTER.
#pragma once

#include <chrono>
#include <optional>
#include <string>

#include <zmq.hpp>

#include "message_frames.h"
#include "posetree/client/curve_keys.h"
#include "posetree/core/result.h"
#include "posetree/daemon/server.h"
#include "replica_protocol.h"
#include "server_state.h"

namespace posetree::daemon {

struct ReplicaSettings {
  std::string broker;  // the broker's back-end endpoint
  std::chrono::milliseconds heartbeat{250};
  int liveness = 3;            // heartbeats missed before the broker counts as gone
  std::uint16_t capacity = 1;  // requests answered at once: the workers and the main loop
  std::string ready_file;      // written once the broker has accepted this replica
  std::optional<client::CurveClientKeys> curve;  // CURVE to a broker with --replica-keys
};

// The link's settings from the daemon's options (its capacity: the workers and the main loop);
// an error when key files do not read.
Result<ReplicaSettings> replica_settings(const ServerOptions& options);

class ReplicaLink {
 public:
  using Clock = std::chrono::steady_clock;

  // Connects `socket` (a DEALER) to the broker and says READY.
  ReplicaLink(zmq::socket_t& socket, const Shared& shared, ReplicaSettings settings);
  // Every message from the broker says it is alive; a one-frame one is its control, handled here
  // (true: nothing more to do with it).
  bool take(Frames& frames, std::size_t count);
  // Heartbeats when due; READY again when the broker went silent, or the index changed build.
  void tick(Clock::time_point now);
  // How long the main loop may wait for messages before the next tick.
  std::chrono::milliseconds wait(Clock::time_point now) const;

 private:
  void send(const replica::Control& control);
  void say_ready(Clock::time_point now);

  zmq::socket_t& socket_;
  const Shared& shared_;
  ReplicaSettings settings_;
  std::string announced_build_;  // the last READY's index identity (build id / section digest)
  const ServedIndex* announced_index_ = nullptr;  // the index it came from (a reload swaps it)
  bool registered_ = false;
  bool refused_ = false;
  bool wrote_ready_file_ = false;
  Clock::time_point last_heard_;
  Clock::time_point last_sent_;
  Clock::time_point last_ready_;
  Clock::time_point next_check_;
};

}  // namespace posetree::daemon
