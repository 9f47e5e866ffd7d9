#include "replica_link.h"

#include <algorithm>
#include <cstdio>

#include <spdlog/spdlog.h>

#include "posetree/core/atomic_file.h"
#include "posetree/protocol/protocol.h"

namespace posetree::daemon {
namespace {

// A refused replica asks again this often (the set may change build once its replicas are gone).
constexpr auto kRetryAfterRefusal = std::chrono::seconds(5);
// Replies for every client of the set leave on this one connection: a deep queue, not a stall.
constexpr int kLinkHighWaterMark = 100000;

// The build id and a digest of every section's type, size and checksum: the build id hashes the
// poses and the seed only, so files built from the same takes with other parameters (another
// encoder, levels) share it, and their answers differ.
std::string index_identity(const ServedIndex& index) {
  std::uint64_t h = 14695981039346656037ull;  // 64-bit FNV-1a
  const auto mix = [&h](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      h ^= (v >> (8 * i)) & 0xFF;
      h *= 1099511628211ull;
    }
  };
  for (const SectionEntry& s : index.mapped().sections()) {
    mix(s.type);
    mix(s.size);
    mix(s.crc);
  }
  char digest[17];
  std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(h));
  return index.build_id() + "/" + digest;
}

}  // namespace

Result<ReplicaSettings> replica_settings(const ServerOptions& options) {
  ReplicaSettings settings;
  settings.broker = options.replica_of;
  settings.heartbeat = std::chrono::milliseconds(options.heartbeat_ms);
  settings.capacity = static_cast<std::uint16_t>(options.threads + 1);
  settings.ready_file = options.ready_file;
  if (options.broker_public.empty() && options.replica_key.empty()) return settings;
  if (options.broker_public.empty() || options.replica_key.empty())
    return Error{"--broker-public and --replica-key go together"};
  std::string error;
  settings.curve =
      client::read_curve_client_keys(options.broker_public, options.replica_key, error);
  if (!error.empty()) return Error{error};
  return settings;
}

ReplicaLink::ReplicaLink(zmq::socket_t& socket, const Shared& shared, ReplicaSettings settings)
    : socket_(socket), shared_(shared), settings_(std::move(settings)) {
  socket_.set(zmq::sockopt::sndhwm, kLinkHighWaterMark);
  socket_.set(zmq::sockopt::rcvhwm, kLinkHighWaterMark);
  if (settings_.curve) client::use_curve_client_keys(socket_, *settings_.curve);
  socket_.connect(settings_.broker);
  const Clock::time_point now = Clock::now();
  last_heard_ = now;
  say_ready(now);
}

void ReplicaLink::send(const replica::Control& control) {
  const std::string bytes = replica::encode(control);
  // Never waits: a broker that does not read loses heartbeats, not the main loop's time.
  if (!socket_.send(zmq::buffer(bytes), zmq::send_flags::dontwait))
    spdlog::debug("replica: control message to {} not sent (queue full)", settings_.broker);
  last_sent_ = Clock::now();
}

void ReplicaLink::say_ready(Clock::time_point now) {
  const std::shared_ptr<const ServedIndex> index = std::atomic_load(&shared_.index);
  replica::Control ready;
  ready.command = replica::Command::kReady;
  ready.protocol = protocol::kProtocolVersion;
  ready.capacity = settings_.capacity;
  ready.text = index_identity(*index);
  announced_build_ = ready.text;
  announced_index_ = index.get();
  registered_ = false;
  last_ready_ = now;
  send(ready);
}

bool ReplicaLink::take(Frames& frames, std::size_t count) {
  last_heard_ = Clock::now();
  if (count != 1) return false;
  Result<replica::Control> control = replica::decode(frames[0].data(), frames[0].size());
  if (!control) {
    spdlog::warn("replica: unreadable control message from the broker: {}",
                 control.error().message);
    return true;
  }
  switch (control.value().command) {
    case replica::Command::kAccepted:
      registered_ = true;
      refused_ = false;
      spdlog::info("replica: registered with the broker at {} (build {}, capacity {})",
                   settings_.broker, announced_build_, settings_.capacity);
      if (!settings_.ready_file.empty() && !wrote_ready_file_) {
        wrote_ready_file_ = true;
        if (const Status written =
                write_file_atomically(settings_.ready_file, settings_.broker + "\n");
            !written)
          spdlog::error("{}", written.error().message);
      }
      break;
    case replica::Command::kRefused:
      if (!refused_)
        spdlog::error("replica: refused by the broker at {}: {} (asking again every {} s)",
                      settings_.broker, control.value().text,
                      std::chrono::duration_cast<std::chrono::seconds>(kRetryAfterRefusal).count());
      refused_ = true;
      registered_ = false;
      break;
    case replica::Command::kUnknown:
      if (!refused_) say_ready(last_heard_);  // the broker restarted: register again
      break;
    case replica::Command::kHeartbeat:
      break;
    case replica::Command::kReady:
      spdlog::warn("replica: the broker sent READY, which only replicas send");
      break;
  }
  return true;
}

void ReplicaLink::tick(Clock::time_point now) {
  // The main loop calls this after every message: the clock's business is looked at a few times
  // per heartbeat only.
  if (now < next_check_) return;
  next_check_ = now + settings_.heartbeat / 8;
  const std::shared_ptr<const ServedIndex> index = std::atomic_load(&shared_.index);
  const auto silence = settings_.heartbeat * settings_.liveness;
  if (index.get() != announced_index_) {
    announced_index_ = index.get();  // a reload, or a private copy of the same file
    if (const std::string identity = index_identity(*index); identity != announced_build_) {
      spdlog::info("replica: now serving build {}; registering it with the broker", identity);
      refused_ = false;
      say_ready(now);
    }
  }
  if (refused_) {
    if (now - last_ready_ >= kRetryAfterRefusal) say_ready(now);
  } else if (registered_ && now - last_heard_ > silence) {
    spdlog::warn("replica: nothing from the broker at {} for {} ms; registering again",
                 settings_.broker,
                 std::chrono::duration_cast<std::chrono::milliseconds>(now - last_heard_).count());
    say_ready(now);
  } else if (!registered_ && now - last_ready_ > silence) {
    say_ready(now);  // READY lost, or no broker yet: ZeroMQ reconnects, we repeat
  }
  if (now - last_sent_ >= settings_.heartbeat) send({replica::Command::kHeartbeat, 0, 0, {}});
}

std::chrono::milliseconds ReplicaLink::wait(Clock::time_point now) const {
  const auto due = std::min(last_sent_ + settings_.heartbeat, next_check_) - now;
  return std::clamp(std::chrono::duration_cast<std::chrono::milliseconds>(due),
                    std::chrono::milliseconds(1), settings_.heartbeat);
}

}  // namespace posetree::daemon
