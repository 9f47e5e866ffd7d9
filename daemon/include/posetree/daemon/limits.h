// The daemon's bounds on what one request may ask for: they keep every request's cost bounded.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace posetree::daemon {

struct Limits {
  std::size_t max_message_bytes = 4u << 20;  // a bigger request is refused unread
  std::uint32_t max_k = 1000;
  std::uint32_t max_list = 100000;        // tree nodes, frames, or candidate motions in a request
  std::uint32_t max_recluster = 2000;     // AP keeps three m x m matrices
  std::uint32_t max_window_frames = 900;  // a raw window: 30 s at 30 fps
  std::uint32_t max_clip_frames = 20000;  // one Clip reply (3.8 MB)
  std::uint32_t max_segments = 100000;    // one Region reply
  std::uint32_t max_ap_iterations = 2000;
  // One Recluster's AP updates, motions^2 x max_iter: 2000 motions at the default 200 iterations.
  std::uint64_t max_recluster_work = 2000ull * 2000ull * 200ull;
  // The server's queues: requests waiting for a worker, a client's requests queued or being
  // answered (beyond either: a Busy reply), and replies a client has not read (beyond: dropped).
  std::uint32_t max_queued = 64;
  std::uint32_t max_in_flight_per_client = 8;
  std::uint32_t max_queued_replies = 32;
  // Memory per peer and in all: bytes of unsent replies per client and in total (beyond: the
  // reply is not queued), requests a client has sent and the daemon not yet read (beyond: ZeroMQ
  // stops reading its connection), and open connections (beyond: closed at the handshake).
  std::uint64_t max_queued_reply_bytes = 1u << 20;
  std::uint64_t max_total_reply_bytes = 32u << 20;
  std::uint32_t max_unread_requests = 16;
  std::uint32_t max_connections = 1100;
  // The kernel's send buffer per connection (SO_SNDBUF; Linux doubles it): without it, loopback
  // autotuning lets each never-reading peer hold megabytes of kernel memory.
  std::uint32_t tcp_send_buffer_bytes = 128u << 10;
  // A client with this many bytes of replies sent and unacknowledged by its kernel has stopped
  // reading (its receive window is shut): its requests are dropped unread while it stays so, as
  // when ZeroMQ's queue for it is full. 0: no such check.
  std::uint32_t max_unacked_reply_bytes = 64u << 10;
  // A client with a CURVE key, or a plain one whose address names it (beyond loopback, or an ipc
  // peer's process), whose replies have gone unread this long (seconds) is disconnected and its
  // key (address) refused at handshakes for ban_seconds: inside ROUTER's fair queue even its
  // dropped requests delay every other client's. A plain client over TCP loopback would reconnect
  // as someone new, so it is only dropped. 0: never.
  double disconnect_unread_seconds = 10;
  double ban_seconds = 300;
};

// The limits as JSON, for Info replies and logs.
std::string limits_json(const Limits& limits);

}  // namespace posetree::daemon
