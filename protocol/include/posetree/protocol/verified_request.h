// A request read from untrusted bytes, as every reader of them does it (the daemon's handler and
// front end, the broker, the web gateway): aligned, verified within bounds, identified.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <flatbuffers/flatbuffers.h>

#include "posetree/protocol/aligned_message.h"
#include "posetree/protocol/protocol.h"

namespace posetree::protocol {

// Bounds on depth and table count keep the verifier's own work bounded.
inline constexpr flatbuffers::uoffset_t kMaxRequestDepth = 16;
inline constexpr flatbuffers::uoffset_t kMaxRequestTables = 1u << 20;

// The request in `data`, or nullptr when it is not one (too short, another identifier, or bytes
// the Verifier refuses). Bytes off an 8-byte boundary are read from `copy` (aligned_message).
inline const Request* verified_request(const void* data, std::size_t size,
                                       std::vector<std::uint64_t>& copy) {
  const std::uint8_t* bytes = aligned_message(data, size, copy);
  flatbuffers::Verifier verifier(bytes, size, kMaxRequestDepth, kMaxRequestTables);
  if (size < 8 || !flatbuffers::BufferHasIdentifier(bytes, kRequestIdentifier) ||
      !verifier.VerifyBuffer<Request>(kRequestIdentifier))
    return nullptr;
  return flatbuffers::GetRoot<Request>(bytes);
}

}  // namespace posetree::protocol
