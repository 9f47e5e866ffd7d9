#include "posetree/format/clip_mirrors.h"

#include "section_bytes.h"

namespace posetree {
namespace {

constexpr std::size_t kHeader = 64;

}  // namespace

std::string encode_clip_mirrors(const ClipMirrors& mirrors) {
  std::string out;
  section_bytes::append<std::uint32_t>(out, static_cast<std::uint32_t>(mirrors.counterpart.size()));
  out.resize(kHeader, '\0');
  for (std::size_t c = 0; c < mirrors.counterpart.size(); ++c) {
    section_bytes::append<std::int32_t>(out, mirrors.counterpart[c]);
    section_bytes::append<std::uint32_t>(out, mirrors.mirrored[c]);
  }
  return out;
}

Result<ClipMirrorsView> view_clip_mirrors(std::string_view bytes,
                                          const std::vector<std::int64_t>& clip_frames) {
  if (bytes.size() < kHeader) return Error{"shorter than its header"};
  const auto count = section_bytes::get<std::uint32_t>(bytes.data());
  if (count != clip_frames.size())
    return Error{"made for " + std::to_string(count) + " clips, not " +
                 std::to_string(clip_frames.size())};
  if (bytes.size() != kHeader + 8 * std::size_t{count})
    return Error{"size is not its header and 8 bytes a clip"};
  ClipMirrorsView v;
  v.entries = reinterpret_cast<const std::int32_t*>(bytes.data() + kHeader);  // aligned section
  const auto n = static_cast<std::int32_t>(count);
  for (std::int32_t c = 0; c < n; ++c) {
    const std::int32_t other = v.counterpart(c);
    const std::string clip = "clip " + std::to_string(c);
    if (v.entries[2 * c + 1] != 0 && v.entries[2 * c + 1] != 1)
      return Error{clip + "'s mirrored flag is not 0 or 1"};
    if (other == -1) {
      if (v.mirrored(c)) return Error{clip + " is a mirror without its original"};
      continue;
    }
    if (other < 0 || other >= n || other == c || v.counterpart(other) != c)
      return Error{clip + "'s counterpart " + std::to_string(other) + " does not pair with it"};
    if (clip_frames[static_cast<std::size_t>(c)] != clip_frames[static_cast<std::size_t>(other)])
      return Error{clip + " and its counterpart have different frame counts"};
    if (v.mirrored(c) == v.mirrored(other))
      return Error{clip + " and its counterpart are not one original and one mirror"};
  }
  return v;
}

}  // namespace posetree
