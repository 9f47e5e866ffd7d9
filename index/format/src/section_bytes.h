// Little-endian scalars in and out of section bytes (the host is little-endian: npy.cpp checks).
#pragma once

#include <cstring>
#include <string>

namespace posetree::section_bytes {

template <class T>
void append(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

template <class T>
T get(const void* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace posetree::section_bytes
