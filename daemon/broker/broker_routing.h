// posetree-broker's routing: clients' requests to replicas with room (queued while none has),
// replicas' replies back to their clients, control messages, heartbeats and timeouts.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>

#include <flatbuffers/flatbuffers.h>
#include <zmq.hpp>

#include "broker.h"
#include "broker_counts.h"
#include "front_end_security.h"
#include "message_frames.h"
#include "replica_set.h"
#include "request_table.h"

namespace posetree::broker {

using Clock = std::chrono::steady_clock;

// A client's message: its routing id, at most a few delimiters (REQ, proxies), the request.
constexpr std::size_t kMaxClientFrames = 6;

struct Broker {
  const BrokerOptions& options;
  zmq::socket_t& frontend;
  zmq::socket_t& backend;
  ReplicaSet replicas;
  RequestTable requests;
  std::shared_ptr<const daemon::KeySet> keys;          // null: no list of client keys
  std::shared_ptr<const daemon::KeySet> replica_keys;  // null: a plain back end
  BrokerCounts counts;
  std::uint64_t next_tag = 1;
  flatbuffers::FlatBufferBuilder builder{512};
  daemon::Frames frames;
  Clock::time_point next_heartbeat;
};

// One client's message: routed to a replica, queued, or answered with our own error.
void take_client_request(Broker& b);
// A replica's message: control, or a reply [replica, client, tag, delimiters..., response].
void take_replica_message(Broker& b);
// Heartbeats out, silent replicas dropped, waits that ran out answered, lost work forgotten.
void keep_time(Broker& b, Clock::time_point now);
// How long the loop may sleep before keep_time has something to do.
std::chrono::milliseconds poll_wait(const Broker& b, Clock::time_point now);

}  // namespace posetree::broker
