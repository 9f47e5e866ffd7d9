#include "connection_monitor.h"

#include <cstdint>
#include <cstring>

namespace posetree::daemon {
namespace {

constexpr const char* kMonitorEndpoint = "inproc://posetreed.monitor";

}  // namespace

ConnectionMonitor::ConnectionMonitor(zmq::context_t& context, zmq::socket_t& socket,
                                     RequestStats& stats)
    : events_(context, zmq::socket_type::pair), stats_(stats) {
  if (zmq_socket_monitor(socket.handle(), kMonitorEndpoint,
                         ZMQ_EVENT_ACCEPTED | ZMQ_EVENT_DISCONNECTED) != 0)
    throw zmq::error_t();
  stats_.monitored.store(true, std::memory_order_release);
  events_.set(zmq::sockopt::linger, 0);
  events_.connect(kMonitorEndpoint);
  thread_ = std::thread([this] { serve(); });
}

ConnectionMonitor::~ConnectionMonitor() {
  join();
}

void ConnectionMonitor::join() {
  if (thread_.joinable()) thread_.join();
}

void ConnectionMonitor::serve() {
  for (;;) {
    zmq::message_t event, address;
    try {
      // An event is two frames: 16-bit event and 32-bit value, then the endpoint.
      if (!events_.recv(event)) continue;
      if (event.more() && !events_.recv(address)) continue;
    } catch (const zmq::error_t&) {
      break;  // ETERM: the daemon is stopping
    }
    if (event.size() < sizeof(std::uint16_t)) continue;
    std::uint16_t id = 0;
    std::memcpy(&id, event.data(), sizeof id);
    if (id == ZMQ_EVENT_ACCEPTED) {
      stats_.connections.fetch_add(1, std::memory_order_relaxed);
      stats_.accepted_total.fetch_add(1, std::memory_order_release);
    }
    if (id == ZMQ_EVENT_DISCONNECTED) stats_.connections.fetch_sub(1, std::memory_order_relaxed);
    if (id == ZMQ_EVENT_MONITOR_STOPPED) break;
  }
  events_.close();
}

}  // namespace posetree::daemon
