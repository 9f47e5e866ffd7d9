// Retargeting through the rest pose: rest layouts vanish, motion stays (README, "Rest pose").
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "import_support.h"
#include "posetree/core/posed_skeleton.h"
#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/motion_importer.h"
#include "posetree/import/rest_retarget.h"
#include "test_support.h"

using namespace posetree;

namespace {

ImportedClip import_with(const std::string& path, Normalization n, double fps = 30) {
  ImportOptions o;
  o.normalization = n;
  o.target_fps = fps;
  return test::imported(path, o);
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
    const std::string to =
        "OFFSET " + std::to_string(sign * length * c) + " " + std::to_string(-length * c) + " 0";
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

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

constexpr double kQuarterPi = 3.14159265358979 / 4;

}  // namespace

TEST_CASE("retargeting forgets a rest layout that directions keep", "[retarget]") {
  // The A-pose BVH lowers the upper arm (the elbow's offset) and the forearm (the hand's). At the
  // file's 24 fps, so that no interpolation bends the bones.
  const std::string tpose = test::source_path("tests/fixtures/mixamo_tiny.bvh");
  const std::string apose = apose_bvh();
  // Every bone through the rest pose: the two rigs give the same poses.
  CHECK(max_difference(import_with(tpose, Normalization::kRest, 24).poses,
                       import_with(apose, Normalization::kRest, 24).poses) < 1e-5);
  // The default keeps the arm's direction, and puts the hand on the forearm's axis: where the
  // rest pose's straight arm points, turned by the forearm. Here that is where directions put it.
  const ImportedClip t = import_with(tpose, Normalization::kRetarget, 24);
  const ImportedClip a = import_with(apose, Normalization::kRetarget, 24);
  const ImportedClip ad = import_with(apose, Normalization::kDirections, 24);
  for (std::size_t f = 0; f < t.poses.size() / kPoseFloats; ++f) {
    const float* pt = &t.poses[f * kPoseFloats];
    const float* pa = &a.poses[f * kPoseFloats];
    const float* pda = &ad.poses[f * kPoseFloats];
    INFO("frame " << f);
    for (int j : {kLElbow, kRElbow, kLWrist, kRWrist}) {
      CHECK(angle_between(bone(pt, j), bone(pa, j)) == Approx(kQuarterPi).margin(1e-4));
      CHECK(angle_between(bone(pa, j), bone(pda, j)) < 1e-4);
    }
    // The hips are placed through the rest pose, the same in both rigs.
    for (int j : {kLHip, kRHip}) CHECK(angle_between(bone(pt, j), bone(pa, j)) < 1e-4);
  }
}

TEST_CASE("a hand joint off the forearm's axis is placed on the axis", "[retarget]") {
  // The Daz rigs put the hand joint 17 degrees off the forearm's line. Here the A-pose rig's left
  // hand offset turns 20 degrees forward: directions follow it, retargeting keeps the hand on the
  // line of the rest pose's straight arm, whatever the forearm's twist (frame 2 twists it).
  std::string s = read_text_file(apose_bvh()).value();
  const double c = std::cos(3.14159265358979 / 4), r = 25 * std::cos(0.349066);
  const std::string on = "OFFSET " + std::to_string(25 * c) + " " + std::to_string(-25 * c) + " 0";
  const std::string off = "OFFSET " + std::to_string(r * c) + " " + std::to_string(-r * c) + " " +
                          std::to_string(25 * std::sin(0.349066));
  REQUIRE(s.find(on) != std::string::npos);
  s.replace(s.find(on), on.size(), off);
  const std::string path = test::write_temp_file("apose_offaxis_tiny.bvh", s);
  const ImportedClip a = import_with(apose_bvh(), Normalization::kRetarget, 24);
  const ImportedClip o = import_with(path, Normalization::kRetarget, 24);
  const ImportedClip od = import_with(path, Normalization::kDirections, 24);
  for (std::size_t f = 0; f < a.poses.size() / kPoseFloats; ++f) {
    INFO("frame " << f);
    const float* pa = &a.poses[f * kPoseFloats];
    const float* po = &o.poses[f * kPoseFloats];
    CHECK(angle_between(bone(pa, kLWrist), bone(po, kLWrist)) < 1e-4);
    CHECK(angle_between(bone(pa, kLWrist), bone(&od.poses[f * kPoseFloats], kLWrist)) > 0.3);
  }
}

namespace {

// mixamo_tiny.bvh with legs divided otherwise (thigh 30, shin 53 for 42 and 41) and frames that
// bend the knees, hips and back, so that keeping each bone's angle would move the foot.
std::string long_shin_bvh() {
  std::string s = read_text_file(test::source_path("tests/fixtures/mixamo_tiny.bvh")).value();
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"OFFSET 0 -42 0", "OFFSET 0 -30 0"},
        {"OFFSET 0 -41 0", "OFFSET 0 -53 0"}}) {
    for (int side = 0; side < 2; ++side) {
      const std::size_t at = s.find(from);
      REQUIRE(at != std::string::npos);
      s.replace(at, from.size(), to);
    }
  }
  s = s.substr(0, s.find("MOTION"));
  std::string motion = "MOTION\nFrames: 3\nFrame Time: 0.0416667\n";
  // Channels: Spine1 X at 10; LeftUpLeg X 52, LeftLeg X 55; RightUpLeg X 64, RightLeg X 67.
  const std::vector<std::vector<std::pair<int, double>>> bends = {
      {}, {{10, 25}, {52, -40}, {55, 70}, {64, -20}, {67, 30}}, {{10, -10}, {52, 30}, {55, 100}}};
  for (const auto& bend : bends) {
    std::vector<double> v(75, 0.0);
    v[1] = 100;
    v[21] = 5, v[22] = 12, v[36] = -5, v[37] = 12;  // the shoulders' position channels
    for (const auto& [k, value] : bend) v[k] = value;
    for (double x : v) motion += std::to_string(x) + " ";
    motion += "\n";
  }
  return test::write_temp_file("long_shin_tiny.bvh", s + motion);
}

// Reach over the sum of the bones, for a chain start -> middle -> end.
double extension(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return (c - a).norm() / ((b - a).norm() + (c - b).norm());
}

Eigen::Vector3d joint(const float* pose, int j) {
  return Eigen::Vector3d(pose[3 * j], pose[3 * j + 1], pose[3 * j + 2]);
}

}  // namespace

TEST_CASE("legs and trunk keep their reach when the rig divides them otherwise", "[retarget]") {
  const std::string path = long_shin_bvh();
  Result<RawClip> raw = read_bvh(path);
  REQUIRE(raw.ok());
  const RawClip& src = raw.value();
  const auto at = [&](std::size_t f, const char* name) {
    return src.position(f, src.find_joint(name));
  };
  const ImportedClip placed = import_with(path, Normalization::kRetarget, 24);
  const ImportedClip kept = import_with(path, Normalization::kDirections, 24);
  REQUIRE(placed.poses.size() == 3 * kPoseFloats);
  double kept_worst = 0;
  for (std::size_t f = 0; f < 3; ++f) {
    INFO("frame " << f);
    const float* p = &placed.poses[f * kPoseFloats];
    const float* d = &kept.poses[f * kPoseFloats];
    const Eigen::Vector3d leg = at(f, "LeftFoot") - at(f, "LeftUpLeg");
    const Eigen::Vector3d back = at(f, "Neck") - at(f, "Hips");
    const double leg_source = extension(at(f, "LeftUpLeg"), at(f, "LeftLeg"), at(f, "LeftFoot"));
    CHECK(extension(joint(p, kLHip), joint(p, kLKnee), joint(p, kLAnkle)) ==
          Approx(leg_source).epsilon(1e-5));
    CHECK(extension(joint(p, kRHip), joint(p, kRKnee), joint(p, kRAnkle)) ==
          Approx(extension(at(f, "RightUpLeg"), at(f, "RightLeg"), at(f, "RightFoot")))
              .epsilon(1e-5));
    CHECK(extension(joint(p, kRoot), joint(p, kSpine), joint(p, kNeck)) ==
          Approx(extension(at(f, "Hips"), at(f, "Spine2"), at(f, "Neck"))).epsilon(1e-5));
    // The reaches point as the source's: the angle between leg and back is kept.
    CHECK(angle_between(joint(p, kLAnkle) - joint(p, kLHip), joint(p, kNeck) - joint(p, kRoot)) ==
          Approx(angle_between(leg, back)).margin(1e-5));
    kept_worst = std::max(
        kept_worst,
        std::abs(extension(joint(d, kLHip), joint(d, kLKnee), joint(d, kLAnkle)) - leg_source));
  }
  // Keeping each bone's direction, the bent leg reaches otherwise.
  CHECK(kept_worst > 0.02);
}

TEST_CASE("an A-pose bind pose in glTF maps onto the T-pose, and motion stays", "[retarget]") {
  const std::string path = test::source_path("tests/fixtures/apose_tiny.gltf");
  const ImportedClip rest = import_with(path, Normalization::kRest);
  CHECK(rest.skeleton == "auto");
  CHECK(rest.source_fps == 30);
  REQUIRE(rest.poses.size() == 3 * kPoseFloats);
  // Key 0 is the rest pose: exactly the standard T-pose.
  const std::array<double, kPoseFloats> tpose = standard_tpose();
  for (int k = 0; k < kPoseFloats; ++k) CHECK(rest.poses[k] == Approx(tpose[k]).margin(1e-6));
  // Key 1 bends the left elbow 90 degrees about z: the T-pose's forearm (+x) turns to +y.
  const Eigen::Vector3d forearm = bone(&rest.poses[kPoseFloats], kLWrist);
  CHECK(forearm.x() == Approx(0).margin(1e-5));
  CHECK(forearm.y() == Approx(1).margin(1e-5));
  CHECK(bone(&rest.poses[kPoseFloats], kLElbow).x() == Approx(1).margin(1e-5));
  // Key 2 turns the whole body about the vertical: facing takes it back to the rest pose.
  for (int k = 0; k < kPoseFloats; ++k)
    CHECK(rest.poses[2 * kPoseFloats + k] == Approx(tpose[k]).margin(1e-5));

  // The default: the upper arm hangs where the A-pose has it, the hand on the line of the rest
  // pose's straight arm, turned as the forearm turns (90 degrees about z at key 1).
  const ImportedClip placed = import_with(path, Normalization::kRetarget);
  CHECK(bone(&placed.poses[0], kLWrist).x() == Approx(std::sqrt(0.5)).margin(1e-5));
  CHECK(bone(&placed.poses[0], kLWrist).y() == Approx(-std::sqrt(0.5)).margin(1e-5));
  CHECK(bone(&placed.poses[kPoseFloats], kLWrist).x() == Approx(std::sqrt(0.5)).margin(1e-5));
  CHECK(bone(&placed.poses[kPoseFloats], kLWrist).y() == Approx(std::sqrt(0.5)).margin(1e-5));
  CHECK(bone(&placed.poses[0], kLElbow).y() == Approx(-std::sqrt(0.5)).margin(1e-5));
  CHECK(bone(&placed.poses[0], kLHip).y() == Approx(-0.8).margin(1e-5));
  // Keeping directions, the hand goes on along the A-pose's forearm.
  const ImportedClip kept = import_with(path, Normalization::kDirections);
  CHECK(bone(&kept.poses[0], kLWrist).y() == Approx(-std::sqrt(0.5)).margin(1e-5));
}

TEST_CASE("a first-frame rest pose: the first frame becomes the T-pose", "[retarget]") {
  // The CMU Daz conversions start with an added T-pose frame; their bind pose is not a T-pose.
  const std::string path = test::source_path("data/cmu/bvh-daz/05_01.bvh");
  ImportOptions o;
  o.normalization = Normalization::kRest;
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
  // The default places hips, shoulders and head as the T-pose does in that frame.
  o.normalization = Normalization::kRetarget;
  o.rest = RestPose::kFirstFrame;
  Result<ImportedClip> placed = import_clip(path, o);
  REQUIRE(placed.ok());
  const float* first = &placed.value().poses[0];
  for (int j = 1; j < kJointCount; ++j) {
    if (!is_placed_bone(j) || j == kLWrist || j == kRWrist) continue;
    const Eigen::Vector3d t(kTPoseDirection[j][0], kTPoseDirection[j][1], kTPoseDirection[j][2]);
    INFO(kJointNames[j]);
    CHECK(angle_between(bone(first, j), t) < 1e-4);
  }
  // The hands lie on the line of the rest pose's straight arms.
  CHECK(angle_between(bone(first, kLWrist), bone(first, kLElbow)) < 1e-4);
  CHECK(angle_between(bone(first, kRWrist), bone(first, kRElbow)) < 1e-4);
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
  map.index[kLHip] = 2;  // root -> b: carried by a, whose offset moves b
  map.index[kRHip] = 5;  // root -> e: e sits on d, so d's parent c carries it
  const std::array<int, kJointCount> carriers = bone_carriers(clip, map);
  CHECK(carriers[kLHip] == 1);
  CHECK(carriers[kRHip] == 3);
}

TEST_CASE("normalization and rest pose names", "[retarget]") {
  CHECK(parse_normalization("Retarget").value() == Normalization::kRetarget);
  CHECK(parse_normalization("directions").value() == Normalization::kDirections);
  CHECK(parse_normalization("rest").value() == Normalization::kRest);
  CHECK(normalization_name(Normalization::kRest) == "rest");
  CHECK(is_placed_bone(kLHip));
  CHECK_FALSE(is_placed_bone(kLKnee));
  CHECK_FALSE(parse_normalization("bones").ok());
  CHECK(parse_rest_pose("first-frame").value() == RestPose::kFirstFrame);
  CHECK_FALSE(parse_rest_pose("tpose").ok());
}
