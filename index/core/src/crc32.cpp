#include "posetree/core/crc32.h"

#include <zlib.h>

namespace posetree {

// zlib's own CRC-32 (the same polynomial and conditioning): about four times faster here than
// the slicing-by-4 tables it replaces, which mattered once the deep check read 800 MB.
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  return static_cast<std::uint32_t>(crc32_z(crc, static_cast<const Bytef*>(data), size));
}

}  // namespace posetree
