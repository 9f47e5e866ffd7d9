// CRC-32 (IEEE 802.3: zlib's crc32, which computes it) for the index file's checksums.
#pragma once

#include <cstddef>
#include <cstdint>

namespace posetree {

// The CRC-32 of `size` bytes, continuing from `crc` (0 to start).
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace posetree
