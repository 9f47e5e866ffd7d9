// posetree-broker: one endpoint for a set of posetreed replicas that map the same index (the
// ZeroMQ guide's load-balancing broker, with Paranoid Pirate heartbeats).
#pragma once

#include <cstdint>
#include <string>

namespace posetree::broker {

struct BrokerOptions {
  std::string bind = "tcp://127.0.0.1:5730";     // the clients' front end
  std::string backend = "tcp://127.0.0.1:5731";  // replicas connect here (posetreed --replica-of)
  std::string ready_file;  // once serving: the front end's endpoint, then the back end's
  std::string build_id;    // the only build accepted; empty: the first replica's
  int heartbeat_ms = 250;
  int liveness = 3;                 // heartbeats a replica may miss before it is dropped
  int queue_timeout_ms = 1000;      // longest wait for a replica with room, then Unavailable
  int request_timeout_ms = 60000;   // a replica's request with no client timeout is forgotten then
  std::uint32_t max_queued = 1024;  // requests waiting for a replica; beyond, Busy
  std::uint32_t max_in_flight_per_client = 8;
  std::uint64_t max_message_bytes = 4u << 20;  // beyond 4x a client is dropped unread
  std::uint32_t max_queued_replies = 32;       // per client (SNDHWM), then replies are dropped
  std::uint32_t max_unread_requests = 16;      // per client (RCVHWM)
  std::uint32_t max_connections = 1100;
  std::string curve_server_key;  // CURVE on the front end (posetree keygen)
  std::string authorized_keys;   // client keys allowed on it (reloaded on SIGHUP)
  std::string replica_keys;      // replica keys allowed on the back end: CURVE there too
  bool insecure = false;         // allow binds beyond loopback without CURVE
};

// Serves until SIGINT or SIGTERM; returns the exit code (non-zero when it cannot start).
int run_broker(const BrokerOptions& options);

}  // namespace posetree::broker
