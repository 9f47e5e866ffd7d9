// Bytes of replies queued to clients and not yet written to their connections, per client and
// in all. A reply is a zero-copy ZeroMQ message whose free callback (run by ZeroMQ's I/O thread
// once the bytes are in the kernel, or dropped with the connection) gives its bytes back, so the
// counts are exact, whatever ZeroMQ does with the message.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include <zmq.hpp>

namespace posetree::daemon {

// One client's unsent replies and their bytes (shared with its messages, which may outlive its
// table entry).
struct QueuedBytes {
  std::atomic<std::int64_t> bytes{0};
  std::atomic<std::int32_t> replies{0};
};

class ReplyBudget {
 public:
  // A client that reads (nothing of it queued) always gets a reply up to this size, whatever
  // others hold: KNN, Info, CenterView and Busy replies reach well-behaved clients under any load.
  static constexpr std::int64_t kAlwaysQueued = 64 << 10;
  // What a queued reply costs beyond its payload: its envelope frames and ZeroMQ's bookkeeping.
  static constexpr std::int64_t kOverhead = 256;

  ReplyBudget(std::uint64_t per_client, std::uint64_t total, std::atomic<std::int64_t>& queued);

  enum class Verdict {
    kQueue,
    kRefuse,  // the client reads, but the reply does not fit: tell it Busy
    kDrop,    // the client has unread replies: it gets nothing more until it reads
  };
  Verdict judge(const QueuedBytes& client, std::size_t size) const;

  // A message holding a copy of `data`, its bytes counted against `client` and the total until
  // ZeroMQ frees it.
  zmq::message_t message(const std::shared_ptr<QueuedBytes>& client, const void* data,
                         std::size_t size);

 private:
  std::int64_t per_client_;
  std::int64_t total_;
  std::atomic<std::int64_t>& queued_;  // in all (Stats reports it)
};

}  // namespace posetree::daemon
