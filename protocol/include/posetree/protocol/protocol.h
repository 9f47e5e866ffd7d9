// The protocol's generated types plus the constants both ends agree on.
#pragma once

#include <cstdint>

#include "posetree/protocol/posetree_generated.h"

namespace posetree::protocol {

// Requests carry "PTQ1" (the schema's file_identifier), responses "PTR1".
inline constexpr const char* kRequestIdentifier = "PTQ1";
inline constexpr const char* kResponseIdentifier = "PTR1";
inline constexpr std::uint16_t kProtocolVersion = static_cast<std::uint16_t>(Version::Current);
// What `posetree` and `posetreed` use when no endpoint is given: loopback only.
inline constexpr const char* kDefaultEndpoint = "tcp://127.0.0.1:5730";

}  // namespace posetree::protocol
