// What the build stages share: progress lines and the stage cache's keys (private to the library).
#pragma once

#include <cstdio>
#include <string>

#include "posetree/build/build_index.h"
#include "posetree/core/crc32.h"

namespace posetree::build_detail {

// A progress line through options.progress, printf-style.
template <class... Args>
void say(const BuildOptions& a, const char* format, Args... args) {
  if (!a.progress) return;
  char text[512];
  std::snprintf(text, sizeof text, format, args...);
  a.progress(text);
}

// A stage's cache key: CRC-32s of the inputs' bytes and of the parameters' text, in hex.
inline std::string key(const std::string& parameters, const void* data, std::size_t size) {
  char text[32];
  std::snprintf(text, sizeof text, "%08x%08x", crc32(data, size),
                crc32(parameters.data(), parameters.size()));
  return text;
}

}  // namespace posetree::build_detail
