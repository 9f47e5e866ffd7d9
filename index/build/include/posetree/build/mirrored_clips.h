// --mirror: each clip's left/right mirror added to the library, as a clip of its own.
#pragma once

#include "posetree/core/pose_set.h"
#include "posetree/core/result.h"
#include "posetree/format/clip_mirrors.h"
#include "posetree/format/clip_tags.h"

namespace posetree {

// The name of clip `name`'s mirror.
std::string mirror_name(const std::string& name);

// Appends to `set` every clip's mirror (named mirror_name(), same source, its frames' left and
// right joints swapped and x negated: normalized poses face +z, so the mirror does too), gives
// each mirror its original's tags (when `tags` has any), and fills `mirrors`. Fails when a
// mirror's name is already a clip's.
Status add_mirrored_clips(PoseSet& set, ClipTags& tags, ClipMirrors& mirrors);

}  // namespace posetree
