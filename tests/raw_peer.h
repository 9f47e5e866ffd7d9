// A bare DEALER peer for the daemon's network tests: it sends raw request bytes behind the
// REQ-style empty delimiter and reads replies (or does not), as a hostile or careless client would.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <zmq.hpp>

#include "posetree/client/client.h"
#include "posetree/client/curve_keys.h"

namespace posetree::test {

struct RawPeer {
  zmq::context_t context;
  zmq::socket_t socket{context, zmq::socket_type::dealer};
  // `rcvhwm` replies (and a 4 KiB kernel buffer) queue on its side while it does not read.
  explicit RawPeer(const std::string& endpoint, int rcvhwm = 1000,
                   const client::CurveClientKeys* keys = nullptr) {
    if (keys) client::use_curve_client_keys(socket, *keys);  // CURVE, as a keyed client connects
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::rcvhwm, rcvhwm);
    socket.set(zmq::sockopt::rcvbuf, 4096);
    socket.connect(endpoint);
  }
  void send(const std::vector<std::uint8_t>& bytes) {
    socket.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
    socket.send(zmq::const_buffer(bytes.data(), bytes.size()), zmq::send_flags::none);
  }
  // The next reply within `timeout_ms`, or a failure.
  client::Reply receive(int timeout_ms) {
    zmq::pollitem_t item{socket.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(timeout_ms)) == 0)
      return client::Reply::failure("no reply");
    zmq::message_t frame;
    std::vector<std::uint8_t> payload;
    bool more = true;
    while (more) {
      (void)socket.recv(frame);
      more = frame.more();
      const auto* p = static_cast<const std::uint8_t*>(frame.data());
      payload.assign(p, p + frame.size());
    }
    return client::Reply::from_bytes(std::move(payload));
  }
  // Whether a reply (of any status) came within `timeout_ms`; it is read and dropped.
  bool answered(int timeout_ms) { return !receive(timeout_ms).bytes().empty(); }
};

}  // namespace posetree::test
