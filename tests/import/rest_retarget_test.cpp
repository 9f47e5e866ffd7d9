// Retargeting through the rest pose: rest layouts vanish, motion stays (README, "Rest pose").
#include <catch2/catch.hpp>

#include <cmath>


#include "posetree/core/posed_skeleton.h"
#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/motion_importer.h"
#include "posetree/import/rest_retarget.h"
#include "test_support.h"

using namespace posetree;

namespace {

ImportedClip import_with(const std::string& path, Normalization n) {
  ImportOptions o;
  o.normalization = n;
  Result<ImportedClip> clip = import_clip(path, o);
  INFO(path);
  REQUIRE(clip.ok());
  return std::move(clip.value());
}

Eigen::Vector3d bone(const float* pose, int j) {
  const int p = kJointParent[j];
  return Eigen::Vector3d(pose[3 * j] - pose[3 * p], pose[3 * j + 1] - pose[3 * p + 1],
                         pose[3 * j + 2] - pose[3 * p + 2]) /
         kStandardBoneLength[j];
}

double max_difference(const std::vector<float>& a, const std::vector<float>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, double(std::abs(a[k] - b[k])));
  return worst;
}

// mixamo_tiny.bvh with its arms' rest offsets turned 45 degrees down (an A-pose); same channels.
std::string apose_bvh() {
  Result<std::string> text = read_text_file(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(text.ok());
  const double c = std::cos(3.14159265358979 / 4);
  std::string s = text.value();
  const auto turn = [&](const std::string& from, double length, double sign) {
    const std::string to = "OFFSET " + std::to_string(sign * length * c) + " " +
                           std::to_string(-length * c) + " 0";
    const std::size_t at = s.find(from);
    REQUIRE(at != std::string::npos);
    s.replace(at, from.size(), to);
  };
  turn("OFFSET 28 0 0", 28, 1);
  turn("OFFSET 25 0 0", 25, 1);
  turn("OFFSET -28 0 0", 28, -1);
  turn("OFFSET -25 0 0", 25, -1);
  return test::write_temp_file("apose_tiny.bvh", s);
}

}  // namespace

TEST_CASE("retargeting forgets a rest layout that directions keep", "[retarget]") {
  const std::string tpose = test::source_path("tests/fixtures/mixamo_tiny.bvh");
  const std::string apose = apose_bvh();
  const ImportedClip t = import_with(tpose, Normalization::kRetarget);
  const ImportedClip a = import_with(apose, Normalization::kRetarget);
  CHECK(max_difference(t.poses, a.poses) < 1e-5);
  // Keeping directions, the A-pose's forearms hang 45 degrees lower in every frame.
  const ImportedClip td = import_with(tpose, Normalization::kDirections);
  const ImportedClip ad = import_with(apose, Normalization::kDirections);
  const double angle = std::acos(bone(&td.poses[0], kLWrist).dot(bone(&ad.poses[0], kLWrist)));
  CHECK(angle == Approx(3.14159265358979 / 4).margin(1e-4));
}

TEST_CASE("an A-pose bind pose in glTF maps onto the T-pose; motion stays", "[retarget]") {
  const std::string path = test::source_path("tests/fixtures/apose_tiny.gltf");
  const ImportedClip clip = import_with(path, Normalization::kRetarget);
  CHECK(clip.skeleton == "auto");
  CHECK(clip.source_fps == 30);
  REQUIRE(clip.poses.size() == 3 * kPoseFloats);
  // Key 0 is the rest pose: exactly the standard T-pose.
  const std::array<double, kPoseFloats> tpose = standard_tpose();
  for (int k = 0; k < kPoseFloats; ++k) CHECK(clip.poses[k] == Approx(tpose[k]).margin(1e-6));
  // Key 1 bends the left elbow 90 degrees about z: the T-pose's forearm (+x) turns to +y.
  const Eigen::Vector3d forearm = bone(&clip.poses[kPoseFloats], kLWrist);
  CHECK(forearm.x() == Approx(0).margin(1e-5));
  CHECK(forearm.y() == Approx(1).margin(1e-5));
  CHECK(bone(&clip.poses[kPoseFloats], kLElbow).x() == Approx(1).margin(1e-5));
  // Key 2 turns the whole body about the vertical: facing takes it back to the rest pose.
  for (int k = 0; k < kPoseFloats; ++k)
    CHECK(clip.poses[2 * kPoseFloats + k] == Approx(tpose[k]).margin(1e-5));
  // Keeping directions, the upper arm hangs as the A-pose has it.
  const ImportedClip kept = import_with(path, Normalization::kDirections);
  CHECK(bone(&kept.poses[0], kLElbow).y() == Approx(-std::sqrt(0.5)).margin(1e-5));
}

TEST_CASE("a first-frame rest pose: the first frame becomes the T-pose", "[retarget]") {
  // The CMU Daz conversions start with an added T-pose frame; their bind pose is not a T-pose.
  const std::string path = test::source_path("data/cmu/bvh-daz/05_01.bvh");
  ImportOptions o;
  o.rest = RestPose::kFirstFrame;
  Result<ImportedClip> clip = import_clip(path, o);
  REQUIRE(clip.ok());
  const std::array<double, kPoseFloats> tpose = standard_tpose();
  for (int k = 0; k < kPoseFloats; ++k)
    CHECK(clip.value().poses[k] == Approx(tpose[k]).margin(1e-5));
  o.rest = RestPose::kBind;
  Result<ImportedClip> bind = import_clip(path, o);
  REQUIRE(bind.ok());
  double off = 0;
  for (int k = 0; k < kPoseFloats; ++k)
    off = std::max(off, double(std::abs(bind.value().poses[k] - tpose[k])));
  CHECK(off > 0.02);
}

TEST_CASE("a bone's carrier skips joints that sit on their parent at rest", "[retarget]") {
  // root -> a (on root) -> b: a's rotation moves b. root -> c (on root) -> d -> e (on d): e sits
  // on d, so the rotation that moves it is c's.
  RawClip clip;
  clip.joint_names = {"root", "a", "b", "c", "d", "e"};
  clip.parents = {-1, 0, 1, 0, 3, 4};
  clip.rest = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {0, 1, 0}};
  JointMap map;
  map.index.fill(0);
  map.index[kLHip] = 2;    // root -> b: carried by a, whose offset moves b
  map.index[kRHip] = 5;    // root -> e: e sits on d, so d's parent c carries it
  const std::array<int, kJointCount> carriers = bone_carriers(clip, map);
  CHECK(carriers[kLHip] == 1);
  CHECK(carriers[kRHip] == 3);
}

TEST_CASE("normalization and rest pose names", "[retarget]") {
  CHECK(parse_normalization("Retarget").value() == Normalization::kRetarget);
  CHECK(parse_normalization("directions").value() == Normalization::kDirections);
  CHECK_FALSE(parse_normalization("bones").ok());
  CHECK(parse_rest_pose("first-frame").value() == RestPose::kFirstFrame);
  CHECK_FALSE(parse_rest_pose("tpose").ok());
}
