// Writes that never leave a partial file at the destination: temporary file, fsync, rename.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// Replaces `path` with `bytes` atomically; on failure the previous file is untouched.
Status write_file_atomically(const std::string& path, std::string_view bytes);

// Replaces several files as one pair (or set): every file is written to a temporary beside its
// destination and fsynced before any destination changes; then the destinations are renamed into
// place in the given order, each rename atomic. A failure before the first rename leaves every
// destination untouched; a failed later rename puts back the files already replaced (from hard
// links made just before each rename; a destination that did not exist is removed again; one that
// cannot be hard-linked, such as a folder, fails the write). Temporaries are
// removed on every failure. What a concurrent reader can see: for the microseconds between the
// renames, the new first file beside the old later ones (never a partial file); a reader that needs
// the pair whole must check it (for labels and exemplars: every label is an exemplar) and retry.
// A crash (power loss) between the renames can leave that mixed state too, which the same check
// detects; no two-path update on POSIX can avoid it without a directory swap.
Status write_files_atomically(const std::vector<std::pair<std::string, std::string_view>>& files);

// Reads a whole binary file (bounded by max_bytes).
Result<std::string> read_binary_file(const std::string& path, std::size_t max_bytes);

}  // namespace posetree
