#include "posetree/format/clip_tags.h"

#include <algorithm>

#include "section_bytes.h"

namespace posetree {
namespace {

constexpr std::size_t kHeader = 64;

using section_bytes::append;
using section_bytes::get;

}  // namespace

std::int64_t ClipTagsView::find(std::string_view name) const {
  const auto at = std::lower_bound(names.begin(), names.end(), name);
  return at != names.end() && *at == name ? at - names.begin() : -1;
}

std::string encode_clip_tags(const ClipTags& tags) {
  std::string out, strings;
  append<std::uint32_t>(out, static_cast<std::uint32_t>(tags.names.size()));
  append<std::uint32_t>(out, static_cast<std::uint32_t>(tags.of_clip.size()));
  std::size_t pairs = 0;
  for (const auto& t : tags.of_clip) pairs += t.size();
  for (const std::string& n : tags.names) strings += n;
  append<std::uint32_t>(out, static_cast<std::uint32_t>(pairs));
  append<std::uint32_t>(out, static_cast<std::uint32_t>(strings.size()));
  out.resize(kHeader, '\0');
  std::uint32_t at = 0;
  for (const std::string& n : tags.names) {
    append<std::uint32_t>(out, at);
    at += static_cast<std::uint32_t>(n.size());
  }
  append<std::uint32_t>(out, at);
  std::uint32_t start = 0;
  for (const auto& t : tags.of_clip) {
    append<std::uint32_t>(out, start);
    start += static_cast<std::uint32_t>(t.size());
  }
  append<std::uint32_t>(out, start);
  for (const auto& t : tags.of_clip)
    for (const std::uint32_t i : t) append<std::uint32_t>(out, i);
  return out + strings;
}

Result<ClipTagsView> view_clip_tags(std::string_view bytes, std::int64_t clips) {
  if (bytes.size() < kHeader) return Error{"shorter than its header"};
  const auto tag_count = get<std::uint32_t>(bytes.data());
  const auto clip_count = get<std::uint32_t>(bytes.data() + 4);
  const auto pairs = get<std::uint32_t>(bytes.data() + 8);
  const auto name_bytes = get<std::uint32_t>(bytes.data() + 12);
  if (clip_count != clips)
    return Error{"made for " + std::to_string(clip_count) + " clips, not " + std::to_string(clips)};
  const std::uint64_t names_at =
      kHeader + 4 * (std::uint64_t{tag_count} + 1 + clip_count + 1 + pairs);
  if (bytes.size() != names_at + name_bytes)
    return Error{"size is not its header, tables and " + std::to_string(name_bytes) +
                 " bytes of names"};
  ClipTagsView v;
  const auto* offsets = reinterpret_cast<const std::uint32_t*>(bytes.data() + kHeader);
  v.clip_start = offsets + tag_count + 1;  // 64-byte aligned section, 4-byte fields
  v.tags = v.clip_start + clip_count + 1;
  if (offsets[0] != 0 || offsets[tag_count] != name_bytes)
    return Error{"name offsets do not span the names"};
  for (std::uint32_t t = 0; t < tag_count; ++t) {
    if (offsets[t + 1] <= offsets[t] || offsets[t + 1] - offsets[t] > kMaxTagBytes)
      return Error{"tag " + std::to_string(t) + " is empty or longer than " +
                   std::to_string(kMaxTagBytes) + " bytes"};
    v.names.push_back(bytes.substr(names_at + offsets[t], offsets[t + 1] - offsets[t]));
    if (t > 0 && !(v.names[t - 1] < v.names[t]))
      return Error{"tag " + std::to_string(t) + " is not after tag " + std::to_string(t - 1)};
  }
  if (v.clip_start[0] != 0 || v.clip_start[clip_count] != pairs)
    return Error{"clip starts do not span the pairs"};
  for (std::uint32_t c = 0; c < clip_count; ++c) {
    if (v.clip_start[c + 1] < v.clip_start[c])
      return Error{"clip " + std::to_string(c) + "'s tags end before they start"};
    for (std::uint32_t p = v.clip_start[c]; p < v.clip_start[c + 1]; ++p) {
      if (v.tags[p] >= tag_count || (p > v.clip_start[c] && v.tags[p] <= v.tags[p - 1]))
        return Error{"clip " + std::to_string(c) + "'s tags are not increasing tag indices"};
    }
  }
  return v;
}

}  // namespace posetree
