// A large zeroed vector whose pages are mapped up front, huge where Linux allows.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "posetree/core/parallel_blocks.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace posetree {

// v = count zeros. Linux is asked for transparent huge pages and to map them all now, `threads`
// parts at once: touching a fresh 400 MB matrix 4 KiB page by page costs up to a second in a VM.
// Both are hints; refused, the zeros are written as before.
template <class T>
void populated_zeros(std::vector<T>& v, std::size_t count, int threads) {
  v.reserve(count);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  const std::uintptr_t huge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t from = (begin + huge - 1) & ~(huge - 1);
  const std::uintptr_t to = (begin + count * sizeof(T)) & ~(huge - 1);
  if (to > from) {
    madvise(reinterpret_cast<void*>(from), to - from, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
    const std::int64_t pages = static_cast<std::int64_t>((to - from) / huge);
    parallel_blocks(pages, threads, [&](std::int64_t first, std::int64_t end) {
      madvise(reinterpret_cast<void*>(from + first * huge),
              static_cast<std::size_t>(end - first) * huge, MADV_POPULATE_WRITE);
    });
#endif
  }
#endif
  v.assign(count, T(0));
}

}  // namespace posetree
