// Counts the front end's open TCP connections from ZeroMQ's socket monitor events (accepted,
// disconnected), on a thread of its own, into Stats' `connections`; the ZAP handler refuses
// handshakes beyond the cap from that count.
#pragma once

#include <thread>

#include <zmq.hpp>

#include "posetree/daemon/request_stats.h"

namespace posetree::daemon {

class ConnectionMonitor {
 public:
  // Starts monitoring `socket` (call before it binds, so that no connection goes uncounted).
  ConnectionMonitor(zmq::context_t& context, zmq::socket_t& socket, RequestStats& stats);
  ConnectionMonitor(const ConnectionMonitor&) = delete;
  ConnectionMonitor& operator=(const ConnectionMonitor&) = delete;
  ~ConnectionMonitor();
  // Waits for the thread (after the context's shutdown()).
  void join();

 private:
  void serve();

  zmq::socket_t events_;
  RequestStats& stats_;
  std::thread thread_;
};

}  // namespace posetree::daemon
