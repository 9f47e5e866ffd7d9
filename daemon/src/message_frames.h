// Multipart ZeroMQ messages as the server moves them: envelope frames, then the request or reply.
#pragma once

#include <array>
#include <cstddef>

#include <zmq.hpp>

namespace posetree::daemon {

inline constexpr std::size_t kMaxFrames = 16;  // envelope frames plus the payload
using Frames = std::array<zmq::message_t, kMaxFrames>;

// Receives every frame of one message into `frames`; returns how many were kept (extra frames
// of an absurd message are drained and dropped).
std::size_t receive_message(zmq::socket_t& socket, Frames& frames);

// As receive_message, but 0 at once when no message waits. Unlike asking ZMQ_EVENTS first, this
// costs no system call while messages keep coming (ZeroMQ looks at its mailbox every 100th).
std::size_t try_receive_message(zmq::socket_t& socket, Frames& frames);

// Sends envelope[0, count) and then `payload` to a ROUTER set to ZMQ_ROUTER_MANDATORY, without
// waiting: false when the peer is gone or its queue of unread replies is full (nothing sent).
bool send_without_waiting(zmq::socket_t& router, zmq::message_t* envelope, std::size_t count,
                          zmq::message_t& payload);

}  // namespace posetree::daemon
