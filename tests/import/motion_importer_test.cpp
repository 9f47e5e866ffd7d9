#include <catch2/catch.hpp>

#include <cmath>

#include "posetree/core/npy.h"
#include "posetree/core/text_input.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

TEST_CASE("folders are searched recursively for motion files only", "[import]") {
  const std::string dir = test::make_temp_dir("tree");
  test::write_temp_file("tree/b/x.BVH", "");
  test::write_temp_file("tree/a/deep/y.amc", "");
  test::write_temp_file("tree/a/notes.txt", "");
  test::write_temp_file("tree/a/skel.asf", "");
  test::write_temp_file("tree/c/take.fbx", "");
  test::write_temp_file("tree/c/take.GLB", "");
  test::write_temp_file("tree/c/take.bin", "");  // a .gltf's buffer, no motion file itself
  Result<std::vector<std::string>> files = find_motion_files({dir});
  REQUIRE(files.ok());
  REQUIRE(files.value().size() == 4);
  CHECK_THAT(files.value()[0], Contains("tree/a/deep/y.amc"));
  CHECK_THAT(files.value()[1], Contains("tree/b/x.BVH"));
  CHECK_THAT(files.value()[2], Contains("tree/c/take.GLB"));
  CHECK_THAT(files.value()[3], Contains("tree/c/take.fbx"));
  CHECK_THAT(find_motion_files({dir + "/a/notes.txt"}).error().message,
             Contains("not a motion file (.bvh, .amc, .fbx, .glb, .gltf, .dae)"));
  CHECK_THAT(find_motion_files({dir + "/a/skel.asf"}).error().message, Contains("give the .amc"));
  CHECK_THAT(find_motion_files({dir + "/nope"}).error().message,
             Contains("no such file or folder"));
  CHECK_THAT(find_motion_files({test::make_temp_dir("empty")}).error().message,
             Contains("no motion files"));
}

TEST_CASE("an AMC finds its ASF beside it", "[import]") {
  Result<std::string> asf = find_asf_beside(test::source_path("data/cmu/asf-amc/01/01_03.amc"));
  REQUIRE(asf.ok());
  CHECK_THAT(asf.value(), Contains("asf-amc/01/01.asf"));
}

TEST_CASE("a clip is resampled to 30 fps and every frame normalized", "[import]") {
  Result<ImportedClip> clip =
      import_clip(test::source_path("data/cmu/asf-amc/01/01_01.amc"), ImportOptions{});
  REQUIRE(clip.ok());
  const ImportedClip& c = clip.value();
  CHECK(c.skeleton == "CMU ASF");
  CHECK(c.up == UpAxis::kPosY);
  CHECK(c.source_frames == 2751);
  REQUIRE(c.poses.size() == 688 * kPoseFloats);  // frames 0, 4, ..., 2748 of 120 fps
  const float* last = &c.poses[687 * kPoseFloats];
  CHECK(std::abs(last[3 * kLHip + 2] - last[3 * kRHip + 2]) < 1e-6);
  CHECK(last[3 * kHead + 1] > 0.5f);  // standing: head well above the root
}

TEST_CASE("a Z-up source is detected and turned Y-up", "[import]") {
  Result<ImportedClip> yup =
      import_clip(test::source_path("tests/fixtures/mixamo_tiny.bvh"), ImportOptions{});
  REQUIRE(yup.ok());
  CHECK(yup.value().up == UpAxis::kPosY);
  CHECK(yup.value().skeleton == "auto");
  // The same rig with every offset and position turned so that +Z is up: (x, y, z) -> (x, -z, y).
  Result<std::string> text = read_text_file(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(text.ok());
  std::string zup;
  std::string_view rest = text.value();
  while (!rest.empty()) {
    const std::size_t nl = rest.find('\n');
    std::string line(rest.substr(0, nl));
    rest = nl == std::string_view::npos ? std::string_view() : rest.substr(nl + 1);
    const std::size_t at = line.find("OFFSET ");
    if (at != std::string::npos) {
      double x, y, z;
      REQUIRE(std::sscanf(line.c_str() + at + 7, "%lf %lf %lf", &x, &y, &z) == 3);
      line = line.substr(0, at) + "OFFSET " + std::to_string(x) + " " + std::to_string(-z) + " " +
             std::to_string(y);
    }
    zup += line + "\n";
  }
  // Frame 0 only: all rotations zero; the root and shoulder positions turn like the offsets.
  std::string values = "0 0 100 0 0 0";
  for (int i = 0; i < 15; ++i) values += " 0";
  values += " 5 0 12 0 0 0";
  for (int i = 0; i < 9; ++i) values += " 0";
  values += " -5 0 12 0 0 0";
  for (int i = 0; i < 33; ++i) values += " 0";
  zup = zup.substr(0, zup.find("Frames: 3")) + "Frames: 1\nFrame Time: 0.0416667\n" + values + "\n";
  const std::string path = test::write_temp_file("zup.bvh", zup);
  Result<ImportedClip> turned = import_clip(path, ImportOptions{});
  REQUIRE(turned.ok());
  CHECK(turned.value().up == UpAxis::kPosZ);
  REQUIRE(turned.value().poses.size() == kPoseFloats);
  for (int k = 0; k < kPoseFloats; ++k)
    CHECK(turned.value().poses[k] == Approx(yup.value().poses[k]).margin(1e-5));
}

TEST_CASE("importing folders: clip table, repeated names, --skip-bad", "[import]") {
  const std::string lib = test::make_temp_dir("lib");
  Result<std::string> daz = read_text_file(test::source_path("data/cmu/bvh-daz/09_01.bvh"));
  REQUIRE(daz.ok());
  test::write_temp_file("lib/a/09_01.bvh", daz.value());
  test::write_temp_file("lib/b/09_01.bvh", daz.value());
  test::write_temp_file("lib/c/broken.bvh", daz.value().substr(0, 5000));
  ImportOptions options;
  test::write_temp_file("lib/readme.txt", "not motion");
  Result<ImportReport> strict = import_motions({lib}, options);
  REQUIRE_FALSE(strict.ok());
  CHECK_THAT(strict.error().message, Contains("broken.bvh"));
  options.skip_bad = true;
  Result<ImportReport> report = import_motions({lib}, options);
  REQUIRE(report.ok());
  const ImportReport& r = report.value();
  REQUIRE(r.poses.clips.size() == 2);
  CHECK(r.poses.clips[0].name == "09_01");
  CHECK(r.poses.clips[1].name == "09_01~2");
  CHECK(r.poses.clips[1].first_frame == r.poses.clips[0].frame_count);
  CHECK(r.poses.clips[0].frame_count == 38);  // 149 frames at 120 fps -> 0, 4, ..., 148
  REQUIRE(r.skipped.size() == 1);
  CHECK_THAT(r.skipped[0].path, Contains("broken.bvh"));
  CHECK_THAT(r.skipped[0].reason, Contains("file ends inside"));
  CHECK(r.skeletons.at("CMU Daz BVH") == 2);

  const std::string poses = test::write_temp_file("out/poses.npy", "");
  const std::string clips = test::write_temp_file("out/clips.csv", "");
  REQUIRE(write_pose_set(r.poses, poses, clips).ok());
  Result<PoseSet> back = read_pose_set(poses, clips);
  REQUIRE(back.ok());
  CHECK(back.value().poses == r.poses.poses);
  CHECK(back.value().clips[1].name == "09_01~2");
  CHECK(back.value().clips[1].fps == 30);
}
