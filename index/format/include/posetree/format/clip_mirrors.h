// Which clips are left/right mirrors of which (section clip_mirrors), so that a mirrored frame's
// original, and an original's mirror, is one lookup away: the same frame of the counterpart clip.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// Section clip_mirrors, little-endian:
//   0 u32 clip count C · 4 zeros to 64 · C x {i32 counterpart (-1: none), u32 mirrored (0 or 1)}
// Counterparts pair up (counterpart[counterpart[c]] == c, never c itself), have the same frame
// count, and exactly one of a pair is the mirrored copy; a mirrored clip always has its original.
struct ClipMirrors {
  std::vector<std::int32_t> counterpart;  // per clip
  std::vector<std::uint8_t> mirrored;     // per clip
  bool empty() const { return counterpart.empty(); }
};

std::string encode_clip_mirrors(const ClipMirrors& mirrors);

struct ClipMirrorsView {
  const std::int32_t* entries = nullptr;  // C x {counterpart, mirrored}
  std::int32_t counterpart(std::int64_t clip) const { return entries[2 * clip]; }
  bool mirrored(std::int64_t clip) const { return entries[2 * clip + 1] != 0; }
};

// Checks the section against the clips' frame counts.
Result<ClipMirrorsView> view_clip_mirrors(std::string_view bytes,
                                          const std::vector<std::int64_t>& clip_frames);

}  // namespace posetree
