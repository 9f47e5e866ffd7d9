// The daemon's ZAP handler (ZeroMQ's authentication protocol, RFC 27): every new connection's
// handshake asks it, on a thread of its own. It closes connections beyond the cap and, with
// CURVE and an authorized-keys file, those whose client key is not listed, and any key (or a plain
// client's address, beyond loopback or an ipc peer's process) banned for a while.
#pragma once

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include <zmq.hpp>

#include "posetree/daemon/request_stats.h"

namespace posetree::daemon {

// Client public keys (Z85) that may connect.
using KeySet = std::unordered_set<std::string>;

// The ZAP domain the front end sets, so that ZeroMQ asks the handler for plain (NULL) connections
// too.
inline constexpr const char* kZapDomain = "posetree";

// The User-Id the handler gives a plain (NULL) client whose address names it (one beyond loopback,
// or an ipc peer's "localhost:uid:gid:pid"): this prefix and the address. A CURVE client's User-Id
// is its public key (Z85).
inline constexpr const char* kAddressUser = "address:";

class ZapHandler {
 public:
  // Binds inproc://zeromq.zap.01 in `context` (before the front end binds: a CURVE handshake
  // without a handler would let any key in) and answers on its thread.
  ZapHandler(zmq::context_t& context, RequestStats& stats, std::uint32_t max_connections);
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;
  ~ZapHandler();

  // From now on only `keys` may connect over CURVE (null: any CURVE key).
  void authorize(std::shared_ptr<const KeySet> keys);
  // The keys now authorized (null: any), for the front end's check of established connections.
  std::shared_ptr<const KeySet> authorized() const;
  // Refuses the handshakes of `key` (a User-Id: a public key, or kAddressUser and an address) until
  // `until` (a client disconnected for not reading).
  void ban(const std::string& key, std::chrono::steady_clock::time_point until);
  bool banned(const std::string& key, std::chrono::steady_clock::time_point now) const;
  // Waits for the thread (after the context's shutdown()).
  void join();

 private:
  void serve();

  zmq::socket_t socket_;
  RequestStats& stats_;
  std::uint32_t max_connections_;
  std::int64_t handshakes_ = 0;  // ZAP requests seen (each follows one accepted connection)
  mutable std::mutex mutex_;
  std::shared_ptr<const KeySet> keys_;
  std::unordered_map<std::string, std::chrono::steady_clock::time_point> banned_;  // until when
  std::thread thread_;
};

}  // namespace posetree::daemon
