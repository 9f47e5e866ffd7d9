// Every kind of bad input gets an error that names the file and line, never a crash or a hang.
#include <catch2/catch.hpp>

#include "posetree/core/text_input.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::string fixture_text() {
  Result<std::string> text = read_text_file(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(text.ok());
  return text.value();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

// Imports `text` saved as `name` and returns the error message (the import must fail).
std::string import_error(const std::string& name, const std::string& text) {
  const std::string path = test::write_temp_file(name, text);
  Result<ImportedClip> clip = import_clip(path, ImportOptions{});
  REQUIRE_FALSE(clip.ok());
  INFO(clip.error().message);
  CHECK_THAT(clip.error().message, Contains(name));
  return clip.error().message;
}

const std::string kFrame2 = "0 100 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 6 12 0";

}  // namespace

TEST_CASE("BVH: truncated files", "[bad]") {
  const std::string text = fixture_text();
  CHECK_THAT(import_error("cut_frames.bvh", text.substr(0, text.rfind(kFrame2))),
             Contains("truncated: 'Frames:' says 3 but the file ends after 2 frames"));
  CHECK_THAT(import_error("cut_mid_line.bvh", text.substr(0, text.rfind(kFrame2) + 30)),
             Contains("cut_mid_line.bvh:137: frame 2 has"));
  CHECK_THAT(import_error("cut_hierarchy.bvh", text.substr(0, 400)), Contains("file ends inside"));
  CHECK_THAT(import_error("cut_header.bvh", text.substr(0, text.find("Frames:"))),
             Contains("truncated: no 'Frames:' line"));
  CHECK_THAT(import_error("empty.bvh", ""), Contains("empty.bvh:1: expected HIERARCHY"));
}

TEST_CASE("BVH: wrong channel counts", "[bad]") {
  const std::string text = fixture_text();
  CHECK_THAT(
      import_error("short_line.bvh", replaced(text, "\n10 100 20 0 0 90", "\n10 100 20 0 0")),
      Contains("short_line.bvh:136: frame 1 has 74 values, the hierarchy declares 75"));
  CHECK_THAT(
      import_error("channels_absurd.bvh",
                   replaced(text, "CHANNELS 6 Xposition", "CHANNELS 7 Xposition")),
      Contains("channels_absurd.bvh:5: count '7' is absurd (limit 6) (CHANNELS of joint 'Hips')"));
  CHECK_THAT(import_error("channels_count.bvh",
                          replaced(text, "CHANNELS 3 Zrotation", "CHANNELS 2 Zrotation")),
             Contains("channels_count.bvh:9: unexpected 'Yrotation' in the hierarchy"));
  CHECK_THAT(import_error("channel_name.bvh", replaced(text, "Zrotation Xrotation Yrotation",
                                                       "Zrotation Xrotation Wrotation")),
             Contains("channel_name.bvh:5: unknown channel 'Wrotation'"));
  CHECK_THAT(import_error("too_many.bvh", text + kFrame2 + "\n"),
             Contains("more frame lines than"));
}

TEST_CASE("BVH: non-numeric, NaN and infinite values", "[bad]") {
  const std::string text = fixture_text();
  CHECK_THAT(import_error("word.bvh", replaced(text, "\n10 100 20", "\n10 abc 20")),
             Contains("word.bvh:136: not a number: 'abc' (frame 1)"));
  CHECK_THAT(import_error("nan.bvh", replaced(text, "\n10 100 20", "\n10 nan 20")),
             Contains("nan.bvh:136: NaN or infinite value: 'nan' (frame 1)"));
  CHECK_THAT(import_error("inf.bvh", replaced(text, "\n10 100 20", "\n10 -inf 20")),
             Contains("inf.bvh:136: NaN or infinite value"));
  CHECK_THAT(import_error("offset.bvh", replaced(text, "OFFSET 0 10 0", "OFFSET 0 1O 0")),
             Contains("offset.bvh:8: not a number: '1O' (OFFSET of joint 'Spine')"));
}

TEST_CASE("BVH: zero and absurd frame counts and frame times", "[bad]") {
  const std::string text = fixture_text();
  CHECK_THAT(import_error("zero.bvh", replaced(text, "Frames: 3", "Frames: 0")),
             Contains("zero.bvh:133: zero frames"));
  CHECK_THAT(import_error("absurd.bvh", replaced(text, "Frames: 3", "Frames: 99999999999")),
             Contains("absurd.bvh:133: count '99999999999' is absurd"));
  CHECK_THAT(import_error("claims_more.bvh", replaced(text, "Frames: 3", "Frames: 9999999")),
             Contains("truncated: 'Frames:' says 9999999"));
  CHECK_THAT(import_error("dt_zero.bvh", replaced(text, "Frame Time: 0.0416667", "Frame Time: 0")),
             Contains("dt_zero.bvh:134: absurd Frame Time 0"));
  CHECK_THAT(
      import_error("dt_big.bvh", replaced(text, "Frame Time: 0.0416667", "Frame Time: 3600")),
      Contains("absurd Frame Time 3600"));
  CHECK_THAT(import_error("dt_nan.bvh", replaced(text, "Frame Time: 0.0416667", "Frame Time: nan")),
             Contains("NaN or infinite value: 'nan' (Frame Time)"));
}

TEST_CASE("BVH: unknown or missing joints", "[bad]") {
  const std::string text = fixture_text();
  // Without elbows and wrists nothing can place the arms.
  std::string no_arms = text;
  for (const char* from : {"LeftForeArm", "RightForeArm", "LeftHand", "RightHand"}) {
    no_arms = replaced(no_arms, from, std::string("Link_") + from);
  }
  CHECK_THAT(import_error("no_arms.bvh", no_arms),
             Contains("cannot place joints l_elbow, l_wrist, r_elbow, r_wrist"));
  CHECK_THAT(import_error("dup.bvh", replaced(text, "JOINT Spine1", "JOINT Spine")),
             Contains("dup.bvh:10: duplicate joint name 'Spine'"));
  CHECK_THAT(import_error("two_roots.bvh", replaced(text, "MOTION", "ROOT Other\n{\n}\nMOTION")),
             Contains("more than one ROOT"));
}

TEST_CASE("AMC and ASF: bad values, bones and structure", "[bad]") {
  Result<std::string> asf_text = read_text_file(test::source_path("data/cmu/asf-amc/01/01.asf"));
  REQUIRE(asf_text.ok());
  Result<std::string> amc_full = read_text_file(test::source_path("data/cmu/asf-amc/01/01_01.amc"));
  REQUIRE(amc_full.ok());
  test::write_temp_file("amc/01.asf", asf_text.value());
  // The first three frames (3 header lines + 3 x 30 bone lines).
  std::string amc = amc_full.value().substr(0, amc_full.value().find("\n4\n") + 1);
  const auto error = [&](const std::string& name, const std::string& text) {
    const std::string path = test::write_temp_file("amc/" + name, text);
    Result<ImportedClip> clip = import_clip(path, ImportOptions{});
    REQUIRE_FALSE(clip.ok());
    CHECK_THAT(clip.error().message, Contains(name));
    return clip.error().message;
  };
  REQUIRE(import_clip(test::write_temp_file("amc/01_ok.amc", amc), ImportOptions{}).ok());
  CHECK_THAT(error("01_bone.amc", replaced(amc, "\nlradius ", "\nlradiux ")),
             Contains("01_bone.amc:21: unknown bone 'lradiux'"));
  CHECK_THAT(
      error("01_count.amc", replaced(amc, "\nlradius 136.231", "\nlradius 136.231 4")),
      Contains("01_count.amc:21: bone 'lradius' has 2 values, its dof list in the ASF has 1"));
  CHECK_THAT(error("01_nan.amc", replaced(amc, "\nlradius 136.231", "\nlradius NaN")),
             Contains("01_nan.amc:21: NaN"));
  CHECK_THAT(error("01_gap.amc", replaced(amc, "\n2\n", "\n7\n")),
             Contains("frame 7 follows frame 1"));
  CHECK_THAT(error("01_missing.amc", replaced(amc, "\nlradius 136.231\n", "\n")),
             Contains("frame 1 lacks bone 'lradius'"));
  CHECK_THAT(error("01_empty.amc", ":FULLY-SPECIFIED\n:DEGREES\n"),
             Contains("01_empty.amc: zero frames"));
  CHECK_THAT(error("01_cut.amc", amc.substr(0, amc.size() - 200)), Contains("lacks bone"));
  const std::string orphan = test::write_temp_file("orphan/02_01.amc", amc);
  test::write_temp_file("orphan/02.asf", replaced(asf_text.value(), "lfemur ltibia", "lfemur"));
  CHECK_THAT(import_clip(orphan, ImportOptions{}).error().message,
             Contains("02.asf:36: bone 'ltibia' is not connected to the root"));
  const std::string lonely = test::write_temp_file("noasf/05_01.amc", amc);
  CHECK_THAT(import_clip(lonely, ImportOptions{}).error().message,
             Contains("05_01.amc: no ASF skeleton found beside it (tried 05.asf, 05_01.asf)"));
}
