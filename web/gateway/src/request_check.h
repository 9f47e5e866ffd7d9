// Checks one browser frame before it reaches the daemon: size, the FlatBuffers verifier, and the
// daemon's limits on k and list lengths, so a bad frame is refused at the gateway.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "gateway_limits.h"
#include "posetree/protocol/protocol.h"

namespace posetree::web {

struct RequestCheck {
  bool ok = false;
  std::uint64_t id = 0;  // the request's id once verified (0 before: the reply cannot name it)
  protocol::StatusCode status = protocol::StatusCode::Ok;
  std::string message;  // why it was refused
  bool slow = false;    // Recluster or a raw window: answered on the session's slow lane
};

RequestCheck check_request(const std::uint8_t* data, std::size_t size, const GatewayLimits& limits);

}  // namespace posetree::web
