#include "replica_protocol.h"

#include <cstring>

namespace posetree::daemon::replica {
namespace {

constexpr char kMagic[4] = {'P', 'T', 'B', '1'};
constexpr std::size_t kHead = sizeof kMagic + 1;  // magic and command
constexpr std::size_t kReadyFields = 4;           // protocol and capacity, little-endian

void put_u16(std::string& out, std::uint16_t v) {
  out.push_back(static_cast<char>(v & 0xFF));
  out.push_back(static_cast<char>(v >> 8));
}

std::uint16_t get_u16(const unsigned char* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}

// Build ids and reasons are printable ASCII, so that logs quote them safely.
bool printable(const std::string& text) {
  for (const char c : text)
    if (c < 0x20 || c > 0x7E) return false;
  return true;
}

}  // namespace

std::string encode(const Control& control) {
  std::string out(kMagic, sizeof kMagic);
  out.push_back(static_cast<char>(control.command));
  if (control.command == Command::kReady) {
    put_u16(out, control.protocol);
    put_u16(out, control.capacity);
    out += control.text.substr(0, kMaxBuildId);
  } else if (control.command == Command::kRefused) {
    out += control.text.substr(0, kMaxReason);
  }
  return out;
}

Result<Control> decode(const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  if (size < kHead || std::memcmp(bytes, kMagic, sizeof kMagic) != 0)
    return Error{"control frame of " + std::to_string(size) + " bytes without the PTB1 magic"};
  Control control;
  control.command = static_cast<Command>(bytes[sizeof kMagic]);
  const char* rest = reinterpret_cast<const char*>(bytes + kHead);
  const std::size_t left = size - kHead;
  switch (control.command) {
    case Command::kReady:
      if (left < kReadyFields + 1 || left > kReadyFields + kMaxBuildId)
        return Error{"READY: " + std::to_string(left) + " bytes of fields, expected 5.." +
                     std::to_string(kReadyFields + kMaxBuildId) +
                     " (protocol, capacity, build id)"};
      control.protocol = get_u16(bytes + kHead);
      control.capacity = get_u16(bytes + kHead + 2);
      control.text.assign(rest + kReadyFields, left - kReadyFields);
      if (control.capacity == 0) return Error{"READY: capacity 0"};
      if (!printable(control.text)) return Error{"READY: the build id is not printable text"};
      return control;
    case Command::kRefused:
      if (left > kMaxReason) return Error{"REFUSED: a reason over 512 bytes"};
      control.text.assign(rest, left);
      if (!printable(control.text)) return Error{"REFUSED: the reason is not printable text"};
      return control;
    case Command::kHeartbeat:
    case Command::kAccepted:
    case Command::kUnknown:
      if (left != 0)
        return Error{std::string("command '") + static_cast<char>(control.command) + "' with " +
                     std::to_string(left) + " bytes of fields, expected none"};
      return control;
  }
  return Error{"unknown command byte " + std::to_string(bytes[sizeof kMagic])};
}

}  // namespace posetree::daemon::replica
