#include "zap_handler.h"

#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "loopback_host.h"

namespace posetree::daemon {
namespace {

using Event = RequestStats::Event;

// A ZAP request's frames: version, request id, domain, address, routing id, mechanism, then the
// mechanism's credentials (CURVE: the client's 32-byte public key).
constexpr std::size_t kMechanismFrame = 5;
constexpr std::size_t kCredentialFrame = 6;

// Whether a plain client's address names it: every process on this machine connects over TCP from a
// loopback address (an IPv4-mapped one on a dual-stack socket), so that one cannot; an ipc peer's
// ends in its ":uid:gid:pid" (libzmq's SO_PEERCRED), which does.
bool names_its_client(const std::string& address) {
  return !address.empty() && !is_loopback_host(address) && address.rfind("::ffff:127.", 0) != 0;
}

std::string z85_of(const zmq::message_t& key) {
  if (key.size() != 32) return {};
  std::array<char, 41> text{};
  if (zmq_z85_encode(text.data(), static_cast<const std::uint8_t*>(key.data()), 32) == nullptr)
    return {};
  return text.data();
}

}  // namespace

ZapHandler::ZapHandler(zmq::context_t& context, RequestStats& stats, std::uint32_t max_connections)
    : socket_(context, zmq::socket_type::rep), stats_(stats), max_connections_(max_connections) {
  socket_.set(zmq::sockopt::linger, 0);
  socket_.bind("inproc://zeromq.zap.01");
  thread_ = std::thread([this] { serve(); });
}

ZapHandler::~ZapHandler() {
  join();
}

void ZapHandler::authorize(std::shared_ptr<const KeySet> keys) {
  const std::lock_guard<std::mutex> lock(mutex_);
  keys_ = std::move(keys);
}

std::shared_ptr<const KeySet> ZapHandler::authorized() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return keys_;
}

void ZapHandler::ban(const std::string& key, std::chrono::steady_clock::time_point until) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  for (auto it = banned_.begin(); it != banned_.end();)  // forget the bans served
    it = it->second <= now ? banned_.erase(it) : std::next(it);
  banned_[key] = until;
}

bool ZapHandler::banned(const std::string& key, std::chrono::steady_clock::time_point now) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = banned_.find(key);
  return it != banned_.end() && now < it->second;
}

void ZapHandler::join() {
  if (thread_.joinable()) thread_.join();
}

void ZapHandler::serve() {
  std::vector<zmq::message_t> request;
  for (;;) {
    request.clear();
    try {
      bool more = true;
      while (more) {
        zmq::message_t frame;
        if (!socket_.recv(frame)) break;
        more = frame.more();
        request.push_back(std::move(frame));
      }
    } catch (const zmq::error_t&) {
      break;  // ETERM: the daemon is stopping
    }
    if (request.size() < kMechanismFrame + 1) continue;
    const std::string mechanism = request[kMechanismFrame].to_string();
    std::string user, refusal;
    // Every handshake follows its connection's accept, but the monitor thread counts accepts on
    // its own time: wait (briefly) until it has counted this one and every one before it.
    ++handshakes_;
    const bool monitored = stats_.monitored.load(std::memory_order_acquire);
    for (int wait = 0; monitored && wait < 2000 &&
                       stats_.accepted_total.load(std::memory_order_acquire) < handshakes_;
         ++wait)
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    if (stats_.connections.load(std::memory_order_relaxed) >
        static_cast<std::int64_t>(max_connections_)) {
      refusal = "too many connections";
      stats_.count(Event::kRefusedConnection);
    } else if (mechanism == "CURVE") {
      user = request.size() > kCredentialFrame ? z85_of(request[kCredentialFrame]) : "";
      const std::shared_ptr<const KeySet> keys = authorized();
      if (user.empty() || (keys && keys->count(user) == 0)) {
        refusal = "client key not authorized";
        stats_.count(Event::kRefusedAuth);
        spdlog::info("refused CURVE client {} from {}: key not in the authorized keys", user,
                     request[3].to_string());
      } else if (banned(user, std::chrono::steady_clock::now())) {
        refusal = "client key refused for a while: it left its replies unread";
        stats_.count(Event::kRefusedAuth);
      }
    } else if (mechanism == "NULL" && names_its_client(request[3].to_string())) {
      // A plain client from another machine (an --insecure bind), or a local process on ipc://,
      // is known by its address.
      user = kAddressUser + request[3].to_string();
      if (banned(user, std::chrono::steady_clock::now())) {
        refusal = "address refused for a while: a client from it left its replies unread";
        stats_.count(Event::kRefusedAuth);
      }
    }
    const bool ok = refusal.empty();
    try {
      const auto more = zmq::send_flags::sndmore;
      socket_.send(zmq::str_buffer("1.0"), more);
      socket_.send(request[1], more);
      socket_.send(zmq::buffer(std::string(ok ? "200" : "400")), more);
      socket_.send(zmq::buffer(ok ? std::string("OK") : refusal), more);
      socket_.send(zmq::buffer(user), more);  // the User-Id property of the client's messages
      socket_.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::none);
    } catch (const zmq::error_t&) {
      break;
    }
  }
  socket_.close();
}

}  // namespace posetree::daemon
