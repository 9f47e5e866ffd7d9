// Writes that never leave a partial file at the destination: temporary file, fsync, rename.
#pragma once

#include <string>
#include <string_view>

#include "posetree/result.h"

namespace posetree {

// Replaces `path` with `bytes` atomically; on failure the previous file is untouched.
Status write_file_atomically(const std::string& path, std::string_view bytes);

// Reads a whole binary file (bounded by max_bytes).
Result<std::string> read_binary_file(const std::string& path, std::size_t max_bytes);

}  // namespace posetree
