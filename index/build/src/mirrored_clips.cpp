#include "posetree/build/mirrored_clips.h"

#include <set>

#include "posetree/core/skeleton16.h"

namespace posetree {

std::string mirror_name(const std::string& name) {
  return name + "~mirror";
}

Status add_mirrored_clips(PoseSet& set, ClipTags& tags, ClipMirrors& mirrors) {
  const std::size_t originals = set.clips.size();
  std::set<std::string> names;
  for (const ClipRecord& c : set.clips) names.insert(c.name);
  for (const ClipRecord& c : set.clips)
    if (names.count(mirror_name(c.name)))
      return Error{"--mirror: clip '" + c.name + "' would mirror into '" + mirror_name(c.name) +
                   "', which is already a clip"};
  mirrors.counterpart.assign(2 * originals, -1);
  mirrors.mirrored.assign(2 * originals, 0);
  const std::int64_t frames = set.frame_count();
  set.poses.resize(static_cast<std::size_t>(2 * frames) * kPoseFloats);
  for (std::size_t c = 0; c < originals; ++c) {
    ClipRecord mirror = set.clips[c];
    mirror.name = mirror_name(mirror.name);
    mirror.first_frame += frames;
    set.clips.push_back(mirror);
    mirrors.counterpart[c] = static_cast<std::int32_t>(originals + c);
    mirrors.counterpart[originals + c] = static_cast<std::int32_t>(c);
    mirrors.mirrored[originals + c] = 1;
  }
  for (std::int64_t f = 0; f < frames; ++f) {
    const float* in = &set.poses[static_cast<std::size_t>(f) * kPoseFloats];
    float* out = &set.poses[static_cast<std::size_t>(frames + f) * kPoseFloats];
    for (int j = 0; j < kJointCount; ++j) {
      const float* from = in + 3 * kMirrorJoint[j];
      out[3 * j] = -from[0];
      out[3 * j + 1] = from[1];
      out[3 * j + 2] = from[2];
    }
  }
  if (!tags.empty())
    for (std::size_t c = 0; c < originals; ++c) tags.of_clip.push_back(tags.of_clip[c]);
  return Ok{};
}

}  // namespace posetree
