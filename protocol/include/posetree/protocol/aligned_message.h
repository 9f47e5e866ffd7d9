// FlatBuffers reads a message's scalars where they lie, so a message must start on an 8-byte
// boundary (its widest scalar). ZeroMQ's zero-copy receive leaves a large message wherever it lay
// in the stream, and a caller's buffer may sit anywhere: read those from an aligned copy, since
// misaligned loads are undefined behaviour (and a fault on strict-alignment CPUs).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace posetree::protocol {

// `data` itself when it starts on an 8-byte boundary, else a copy of its `size` bytes in `copy`
// (words, so aligned; it keeps its capacity for the next message).
inline const std::uint8_t* aligned_message(const void* data, std::size_t size,
                                           std::vector<std::uint64_t>& copy) {
  if (reinterpret_cast<std::uintptr_t>(data) % alignof(std::uint64_t) == 0)
    return static_cast<const std::uint8_t*>(data);
  copy.resize((size + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t));
  if (size > 0) std::memcpy(copy.data(), data, size);
  return reinterpret_cast<const std::uint8_t*>(copy.data());
}

}  // namespace posetree::protocol
