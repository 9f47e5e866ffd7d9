// What the build stages share: progress lines and the stage cache's keys (private to the library).
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "posetree/build/build_index.h"
#include "posetree/core/crc32.h"
#include "posetree/core/unrooted_tree.h"
#include "posetree/format/index_contents.h"
#include "posetree/tree/quartets.h"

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

// What tells one index's contents from another's, for replicas and clients to compare: CRC-32s
// of the poses, the codes (the encoder's output), the exemplars, the tags and the mirrors, and of
// the parameters' text (the tree's and the hierarchy's), in hex.
std::string build_identity(const IndexContents& c, const std::string& parameters);

// The exemplars' poses, one after another: what the tree and hierarchy stages' keys cover.
std::vector<float> exemplar_poses(const IndexContents& c);

// The quartets' options from the build's (K, R, decay, cap, seed).
QuartetOptions quartet_options(const BuildOptions& a);

// Every cache entry has a sidecar PATH.crc32 with the CRC-32 of its bytes, written after the
// entry: an entry whose sidecar is missing or differs (a run killed between the two, a disk that
// changed bits, a hand edit) is not trusted, and its stage runs again.
bool cache_entry_intact(const std::string& path);
Status seal_cache_entry(const std::string& path);

// A tree cached as its edges (an npy of E x 2 int64), trusted only when it is a whole tree over
// `leaves` leaves; written as such, so the numbering is kept exactly.
std::optional<UnrootedTree> read_cached_tree(const std::string& path, int leaves);
Status write_cached_tree(const std::string& path, const UnrootedTree& tree);

}  // namespace posetree::build_detail
