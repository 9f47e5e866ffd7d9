// What a posetreed replica and posetree-broker say to each other on the broker's back end besides
// the requests and replies they pass: one-frame control messages (a request or reply is never
// one frame: it carries the client's envelope and the broker's tag).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "posetree/core/result.h"

namespace posetree::daemon::replica {

inline constexpr std::size_t kMaxBuildId = 64;
inline constexpr std::size_t kMaxReason = 512;
// The broker's tag travels as one 8-byte frame after the client's routing id.
inline constexpr std::size_t kTagBytes = 8;

enum class Command : char {
  kReady = 'R',      // replica: serves this build, takes this many requests at once
  kHeartbeat = 'H',  // either way: still alive
  kAccepted = 'A',   // broker: registered, requests follow
  kRefused = 'X',    // broker: not registered (another build, another protocol), with why
  kUnknown = 'U',    // broker: a heartbeat from a replica it does not know; send READY again
};

struct Control {
  Command command = Command::kHeartbeat;
  std::uint16_t protocol = 0;  // READY: the request protocol version the replica answers
  std::uint16_t capacity = 0;  // READY: requests it answers at once (its workers and main loop)
  std::string text;  // READY: the index's build id and section digest ("ID/DIGEST"); REFUSED: why
};

// The control frame's bytes: "PTB1", the command, then READY's fields or REFUSED's reason.
std::string encode(const Control& control);
// Reads a control frame; the error says which part is wrong (a hostile peer's bytes).
Result<Control> decode(const void* data, std::size_t size);

}  // namespace posetree::daemon::replica
