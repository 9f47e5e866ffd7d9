// Counters and latency histograms per request type, shared by the workers without locks.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>

#include "posetree/protocol/protocol.h"

namespace posetree::daemon {

// Request types by RequestBody value; slot 0 counts requests whose type could not be read.
inline constexpr int kRequestTypes = static_cast<int>(protocol::RequestBody::MAX) + 1;

class RequestStats {
 public:
  RequestStats();
  // One served request of `type` (out-of-range types count in slot 0).
  void record(int type, bool ok, double seconds);
  void record_reload() { reloads_.fetch_add(1, std::memory_order_relaxed); }

  // What the server did instead of answering, or around the answers (Stats reports each).
  enum class Event {
    kBusy,
    kExpired,
    kDroppedReply,
    kReloadRefused,
    kDetachedCopy,
    kRefusedConnection,  // closed at the handshake: the connection cap
    kRefusedAuth,        // a handshake or a request whose key is not authorized
    kRefusedReplyBytes,  // a reply beyond its client's or the daemon's budget of unsent bytes
    kDisconnected,       // a connection of a keyed (or addressed) client left unread, shut down
    kCount
  };
  void count(Event event) {
    events_[static_cast<int>(event)].fetch_add(1, std::memory_order_relaxed);
  }
  std::uint64_t events(Event event) const {
    return events_[static_cast<int>(event)].load(std::memory_order_relaxed);
  }

  // Levels, not counts: connections open now, and bytes of replies queued but not yet sent
  // (written by the threads that see them change, read by Stats).
  std::atomic<std::int64_t> connections{0};
  // Connections accepted since the start (after `connections` counted each): the ZAP handler
  // waits until this covers every handshake it has seen, so its count is never behind.
  std::atomic<std::int64_t> accepted_total{0};
  std::atomic<bool> monitored{false};  // a ConnectionMonitor counts these connections
  std::atomic<std::int64_t> queued_reply_bytes{0};

  struct Summary {
    std::uint64_t served = 0, errors = 0;
    double p50_us = 0, p99_us = 0, p999_us = 0;
  };
  Summary summary(int type) const;
  std::uint64_t reloads() const { return reloads_.load(std::memory_order_relaxed); }
  double uptime_s() const;

  // Histogram buckets: 8 per power of two of nanoseconds, from 1 ns to ~1000 s.
  static constexpr int kBuckets = 8 * 40;

 private:
  struct PerType {
    std::atomic<std::uint64_t> served{0};
    std::atomic<std::uint64_t> errors{0};
    std::array<std::atomic<std::uint64_t>, kBuckets> buckets{};
  };
  std::array<PerType, kRequestTypes> types_;
  std::atomic<std::uint64_t> reloads_{0};
  std::array<std::atomic<std::uint64_t>, static_cast<int>(Event::kCount)> events_{};
  std::chrono::steady_clock::time_point start_;
};

// The name of a request type ("knn", "tree", ...; "invalid" for slot 0).
const char* request_type_name(int type);

}  // namespace posetree::daemon
