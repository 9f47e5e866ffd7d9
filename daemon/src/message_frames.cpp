#include "message_frames.h"

#include <cerrno>

namespace posetree::daemon {

std::size_t receive_message(zmq::socket_t& socket, Frames& frames) {
  std::size_t count = 0;
  bool more = true;
  while (more) {
    zmq::message_t& target = count < kMaxFrames ? frames[count] : frames[kMaxFrames - 1];
    if (!socket.recv(target, zmq::recv_flags::none)) return 0;
    more = target.more();
    if (count < kMaxFrames) ++count;
  }
  return count;
}

bool send_without_waiting(zmq::socket_t& router, zmq::message_t* envelope, std::size_t count,
                          zmq::message_t& payload) {
  try {
    // The first frame decides: ZeroMQ checks the peer's queue then and sends the rest with it.
    const auto more = zmq::send_flags::sndmore | zmq::send_flags::dontwait;
    for (std::size_t f = 0; f < count; ++f) {
      if (!router.send(envelope[f], more)) return false;
    }
    return router.send(payload, zmq::send_flags::dontwait).has_value();
  } catch (const zmq::error_t& e) {
    if (e.num() == EHOSTUNREACH) return false;  // the peer disconnected
    throw;
  }
}

}  // namespace posetree::daemon
