// FBX and glTF through assimp: the skeleton, its bind pose, sampling, and errors naming the file.
#include <catch2/catch.hpp>

#include <regex>

#include "posetree/core/text_input.h"
#include "posetree/import/motion_importer.h"
#include "posetree/import/scene_reader.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::string fixture_text() {
  Result<std::string> text = read_text_file(test::source_path("tests/fixtures/apose_tiny.gltf"));
  REQUIRE(text.ok());
  return text.value();
}

}  // namespace

TEST_CASE("a glTF skeleton: joints, rest pose and sampled frames", "[scene]") {
  Result<SceneClip> scene = read_scene(test::source_path("tests/fixtures/apose_tiny.gltf"), 60, 0);
  REQUIRE(scene.ok());
  const RawClip& clip = scene.value().clip;
  CHECK(clip.format == "gltf");
  CHECK(scene.value().key_fps == 30);
  CHECK(scene.value().key_frames == 3);
  // The skinned mesh node is no joint; every bone is, under its parent.
  CHECK(clip.find_joint("Body") < 0);
  const int hand = clip.find_joint("LeftHand");
  const int forearm = clip.find_joint("LeftLowerArm");
  REQUIRE(hand >= 0);
  REQUIRE(forearm >= 0);
  CHECK(clip.parents[hand] == forearm);
  // Rest from the inverse bind matrices: the A-pose's hand, 45 degrees below the elbow.
  const Eigen::Vector3d d = clip.rest[hand] - clip.rest[forearm];
  CHECK(d.x() == Approx(0.25 * std::sqrt(0.5)).margin(1e-6));
  CHECK(d.y() == Approx(-0.25 * std::sqrt(0.5)).margin(1e-6));
  // Frame 0 is the first key; then 60 fps samples over 2/30 s: 5 frames, the middle one halfway
  // through the elbow's 90 degree bend (slerp: 45 degrees).
  REQUIRE(clip.frame_count() == 1 + 5);
  const Eigen::Quaterniond half = clip.rotation(1 + 1, forearm);
  CHECK(Eigen::AngleAxisd(half).angle() == Approx(3.14159265358979 / 4).margin(1e-5));
  // Skipping a key frame starts the samples at 1/30 s: the bent elbow.
  Result<SceneClip> skipped =
      read_scene(test::source_path("tests/fixtures/apose_tiny.gltf"), 30, 1);
  REQUIRE(skipped.ok());
  REQUIRE(skipped.value().clip.frame_count() == 1 + 2);
  CHECK(Eigen::AngleAxisd(skipped.value().clip.rotation(1, forearm)).angle() ==
        Approx(3.14159265358979 / 2).margin(1e-5));
}

TEST_CASE("bad scene files give errors naming the file", "[scene]") {
  const std::string text = fixture_text();
  const std::string truncated = test::write_temp_file("scene/cut.gltf", text.substr(0, 900));
  Result<ImportedClip> cut = import_clip(truncated, ImportOptions{});
  REQUIRE_FALSE(cut.ok());
  CHECK_THAT(cut.error().message, Contains("cut.gltf: cannot read"));

  // No animation: a skeleton alone is not a motion.
  std::string still = text;
  const std::size_t at = still.find("\"animations\"");
  REQUIRE(at != std::string::npos);
  still.replace(at, std::string("\"animations\"").size(), "\"unused_animations\"");
  Result<ImportedClip> none = import_clip(test::write_temp_file("scene/still.gltf", still), {});
  REQUIRE_FALSE(none.ok());
  CHECK_THAT(none.error().message, Contains("still.gltf: no animation"));

  Result<ImportedClip> missing = import_clip(test::make_temp_dir("scene") + "/nope.fbx", {});
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Contains("nope.fbx: cannot open"));

  // Not FBX at all, under an FBX name.
  Result<ImportedClip> junk =
      import_clip(test::write_temp_file("scene/junk.fbx", "this is not an FBX file\n"), {});
  REQUIRE_FALSE(junk.ok());
  CHECK_THAT(junk.error().message, Contains("junk.fbx: cannot read"));

  // Bones the joint map cannot place: the same error as BVH, naming the file.
  std::string renamed = std::regex_replace(text, std::regex("\"Left"), "\"Port");
  Result<ImportedClip> unmapped =
      import_clip(test::write_temp_file("scene/port.gltf", renamed), {});
  REQUIRE_FALSE(unmapped.ok());
  CHECK_THAT(unmapped.error().message, Contains("port.gltf: cannot place joints l_shoulder"));
}
