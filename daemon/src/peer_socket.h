// What the kernel knows of a peer's connection, which ZeroMQ does not tell: how many bytes of the
// replies sent to it are still unacknowledged. A peer whose receive window stays shut has stopped
// reading, though ZeroMQ's queue for it is empty (the kernel buffers hold its replies).
#pragma once

#include <cstdint>

#include <zmq.hpp>

namespace posetree::daemon {

// Bytes sent to the peer that `frame` came from and not yet acknowledged by it (SIOCOUTQ on the
// connection's descriptor, ZMQ_SRCFD); -1 when unknown (inproc, or the descriptor is gone). Ask a
// frame received from the wire: the ROUTER's routing-id frame carries no descriptor.
std::int64_t unacknowledged_bytes(const zmq::message_t& frame);

// The descriptor of the connection `frame` came from (ZMQ_SRCFD), or -1 when unknown or when the
// descriptor's peer is no longer the frame's sender's address (its connection closed and the number
// went to another): a descriptor to shut down must be the sender's.
int sender_descriptor(const zmq::message_t& frame);

}  // namespace posetree::daemon
