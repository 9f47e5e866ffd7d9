// --mirror: each clip's mirror joins the library, left and right swapped, paired with its
// original in section clip_mirrors, which refuses pairs that do not pair.
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/build/mirrored_clips.h"
#include "posetree/core/skeleton16.h"

namespace {

posetree::PoseSet two_clips() {
  posetree::PoseSet set;
  set.clips = {{"01_01", "a.bvh", 0, 2, 30.0}, {"02_01", "b.bvh", 2, 1, 30.0}};
  for (int i = 0; i < 3 * posetree::kPoseFloats; ++i) set.poses.push_back(0.01f * i);
  return set;
}

}  // namespace

TEST_CASE("mirroring adds every clip's mirror: left and right swapped, x negated, tags kept") {
  posetree::PoseSet set = two_clips();
  posetree::ClipTags tags;
  tags.names = {"walk"};
  tags.of_clip = {{0}, {}};
  posetree::ClipMirrors mirrors;
  REQUIRE(posetree::add_mirrored_clips(set, tags, mirrors).ok());
  REQUIRE(set.clips.size() == 4);
  CHECK(set.clips[2].name == "01_01~mirror");
  CHECK(set.clips[2].first_frame == 3);
  CHECK(set.clips[3].first_frame == 5);
  CHECK(set.clips[3].source == "b.bvh");
  CHECK(set.frame_count() == 6);
  CHECK(mirrors.counterpart == std::vector<std::int32_t>{2, 3, 0, 1});
  CHECK(mirrors.mirrored == std::vector<std::uint8_t>{0, 0, 1, 1});
  CHECK(tags.of_clip == std::vector<std::vector<std::uint32_t>>{{0}, {}, {0}, {}});
  // Frame 1's left wrist is frame 4's right wrist with x negated; the head stays, x negated.
  const float* original = &set.poses[1 * posetree::kPoseFloats];
  const float* mirror = &set.poses[4 * posetree::kPoseFloats];
  CHECK(mirror[3 * posetree::kRWrist] == -original[3 * posetree::kLWrist]);
  CHECK(mirror[3 * posetree::kRWrist + 1] == original[3 * posetree::kLWrist + 1]);
  CHECK(mirror[3 * posetree::kLAnkle + 2] == original[3 * posetree::kRAnkle + 2]);
  CHECK(mirror[3 * posetree::kHead] == -original[3 * posetree::kHead]);

  std::vector<std::int64_t> frames;
  for (const auto& c : set.clips) frames.push_back(c.frame_count);
  const std::string bytes = posetree::encode_clip_mirrors(mirrors);
  auto view = posetree::view_clip_mirrors(bytes, frames);
  REQUIRE(view.ok());
  CHECK(view.value().counterpart(1) == 3);
  CHECK(view.value().mirrored(3));
  CHECK_FALSE(view.value().mirrored(1));
}

TEST_CASE("mirroring refuses a clip whose mirror's name is taken, and the section refuses bad pairs") {
  posetree::PoseSet set = two_clips();
  set.clips[1].name = "01_01~mirror";
  posetree::ClipTags tags;
  posetree::ClipMirrors mirrors;
  const auto taken = posetree::add_mirrored_clips(set, tags, mirrors);
  REQUIRE_FALSE(taken.ok());
  CHECK(taken.error().message ==
        "--mirror: clip '01_01' would mirror into '01_01~mirror', which is already a clip");

  const std::vector<std::int64_t> frames = {2, 1, 2, 1};
  const auto refused = [&](posetree::ClipMirrors m) {
    return posetree::view_clip_mirrors(posetree::encode_clip_mirrors(m), frames).error().message;
  };
  CHECK(refused({{2, 3, 1, 0}, {0, 0, 1, 1}}) == "clip 0's counterpart 2 does not pair with it");
  CHECK(refused({{3, 2, 1, 0}, {0, 0, 1, 1}}) ==
        "clip 0 and its counterpart have different frame counts");
  CHECK(refused({{2, 3, 0, 1}, {0, 1, 1, 1}}) ==
        "clip 1 and its counterpart are not one original and one mirror");
  CHECK(refused({{-1, 3, -1, 1}, {0, 0, 1, 1}}) == "clip 2 is a mirror without its original");
}
