// Each clip's tags (section clip_tags): action, performer, shoot day, select/NG, ..., which the
// daemon's filters name to include or exclude clips.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// Section clip_tags, little-endian:
//   0 u32 tag count T · 4 u32 clip count C · 8 u32 pair count P · 12 u32 name bytes S ·
//   16 zeros to 64 · (T + 1) u32 name offsets into the names · (C + 1) u32 clip starts into the
//   pairs · P u32 tag indices · S bytes of names
// Names are distinct, non-empty and sorted (bytewise); clip c's tags are pairs
// [start[c], start[c + 1]), strictly increasing indices into the names.
struct ClipTags {
  std::vector<std::string> names;                   // sorted, distinct
  std::vector<std::vector<std::uint32_t>> of_clip;  // per clip, sorted indices into names
  bool empty() const { return names.empty(); }
};

// The longest tag name a file may hold.
constexpr std::size_t kMaxTagBytes = 256;

// The section's bytes.
std::string encode_clip_tags(const ClipTags& tags);

// The section in a mapped file.
struct ClipTagsView {
  std::vector<std::string_view> names;        // sorted
  const std::uint32_t* clip_start = nullptr;  // C + 1
  const std::uint32_t* tags = nullptr;        // P

  // Index of `name` among the names, or -1.
  std::int64_t find(std::string_view name) const;
  std::uint32_t tag_count(std::int64_t clip) const {
    return clip_start[clip + 1] - clip_start[clip];
  }
  const std::uint32_t* tags_of(std::int64_t clip) const { return tags + clip_start[clip]; }
};

// Checks the counts against the index's clips, the offsets and the order of names and indices.
Result<ClipTagsView> view_clip_tags(std::string_view bytes, std::int64_t clips);

}  // namespace posetree
