// A posetree Response with an error status, built by the gateway itself, so the browser reads
// the gateway's refusals exactly as it reads the daemon's.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/protocol/protocol.h"

namespace posetree::web {

std::vector<std::uint8_t> error_reply(std::uint64_t id, protocol::StatusCode status,
                                      const std::string& message);

}  // namespace posetree::web
