#include "message_frames.h"

#include <cerrno>

namespace posetree::daemon {

namespace {

// The frames after `frames[0, count)`: a message's parts arrive together, so none waits.
std::size_t receive_rest(zmq::socket_t& socket, Frames& frames, std::size_t count, bool more) {
  while (more) {
    zmq::message_t& target = count < kMaxFrames ? frames[count] : frames[kMaxFrames - 1];
    if (!socket.recv(target, zmq::recv_flags::none)) return 0;
    more = target.more();
    if (count < kMaxFrames) ++count;
  }
  return count;
}

}  // namespace

std::size_t receive_message(zmq::socket_t& socket, Frames& frames) {
  return receive_rest(socket, frames, 0, true);
}

std::size_t try_receive_message(zmq::socket_t& socket, Frames& frames) {
  if (!socket.recv(frames[0], zmq::recv_flags::dontwait)) return 0;
  return receive_rest(socket, frames, 1, frames[0].more());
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
