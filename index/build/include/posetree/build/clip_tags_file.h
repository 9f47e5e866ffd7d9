// `--clip-tags FILE`: a CSV of clip name, then its tags (action, performer, shoot day, select/NG).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/core/result.h"
#include "posetree/format/clip_tags.h"

namespace posetree {

// One record a line: `clip,tag,tag,...` (RFC 4180 quoting; blank lines and '#' lines skipped; a
// first line whose first field is "clip" is a header). Every name must be one of `clips`, at
// most once; tags are trimmed, non-empty, at most kMaxTagBytes, without control characters.
// Clips the file does not list have no tags. Errors name the file and line.
Result<ClipTags> parse_clip_tags_csv(std::string_view text, const std::string& path,
                                     const std::vector<ClipRecord>& clips);
Result<ClipTags> read_clip_tags_csv(const std::string& path, const std::vector<ClipRecord>& clips);

}  // namespace posetree
