#include <catch2/catch.hpp>

#include "posetree/import/asf_amc_reader.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::string mapped(const RawClip& clip, const JointMap& map, Joint j) {
  return clip.joint_names[map.index[j]];
}

}  // namespace

TEST_CASE("built-in maps are chosen for the CMU skeletons", "[joint_map]") {
  Result<RawClip> daz = read_bvh(test::source_path("data/cmu/bvh-daz/05_01.bvh"));
  REQUIRE(daz.ok());
  Result<JointMap> map = resolve_joint_map(daz.value(), std::nullopt);
  REQUIRE(map.ok());
  CHECK(map.value().origin == "CMU Daz BVH");
  CHECK(mapped(daz.value(), map.value(), kLElbow) == "lForeArm");

  Result<AsfSkeleton> asf = read_asf(test::source_path("data/cmu/asf-amc/01/01.asf"));
  REQUIRE(asf.ok());
  Result<RawClip> amc = parse_amc("1\nroot 0 0 0 0 0 0\n", "one.amc", asf.value(), 120);
  REQUIRE_FALSE(amc.ok());  // every bone with dofs must be in each frame
  CHECK_THAT(amc.error().message, Contains("one.amc:2: frame 1 lacks bone"));
}

TEST_CASE("auto-detection places Mixamo-style names", "[joint_map]") {
  Result<RawClip> clip = read_bvh(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(clip.ok());
  Result<JointMap> map = resolve_joint_map(clip.value(), std::nullopt);
  REQUIRE(map.ok());
  const RawClip& c = clip.value();
  CHECK(map.value().origin == "auto");
  CHECK(mapped(c, map.value(), kRoot) == "Hips");
  CHECK(mapped(c, map.value(), kSpine) == "Spine2");  // where both arms meet
  CHECK(mapped(c, map.value(), kNeck) == "Neck");
  CHECK(mapped(c, map.value(), kLShoulder) == "LeftArm");  // not the clavicle "LeftShoulder"
  CHECK(mapped(c, map.value(), kRElbow) == "RightForeArm");
  CHECK(mapped(c, map.value(), kLWrist) == "LeftHand");
  CHECK(mapped(c, map.value(), kLHip) == "LeftUpLeg");
  CHECK(mapped(c, map.value(), kRKnee) == "RightLeg");
  CHECK(mapped(c, map.value(), kRAnkle) == "RightFoot");
}

TEST_CASE("auto-detection reads side prefixes and suffixes in several spellings", "[joint_map]") {
  RawClip clip;
  clip.source = "rig.bvh";
  const std::vector<std::pair<std::string, int>> joints = {
      {"pelvis", -1},    {"spine_01", 0},    {"spine_02", 1},   {"neck_01", 2}, {"head", 3},
      {"clavicle_l", 2}, {"upperarm_l", 5},  {"lowerarm_l", 6}, {"hand_l", 7},  {"clavicle_r", 2},
      {"upperarm_r", 9}, {"lowerarm_r", 10}, {"hand_r", 11},    {"L_Thigh", 0}, {"L_Calf", 13},
      {"L_Foot", 14},    {"R_Thigh", 0},     {"R_Calf", 16},    {"R_Foot", 17}};
  for (const auto& [name, parent] : joints) {
    clip.joint_names.push_back(name);
    clip.parents.push_back(parent);
    clip.rest.push_back(Eigen::Vector3d(static_cast<double>(clip.rest.size()), 1, 0));
  }
  Result<JointMap> map = detect_joint_map(clip);
  REQUIRE(map.ok());
  CHECK(mapped(clip, map.value(), kSpine) == "spine_02");
  CHECK(mapped(clip, map.value(), kNeck) == "neck_01");
  CHECK(mapped(clip, map.value(), kLShoulder) == "upperarm_l");
  CHECK(mapped(clip, map.value(), kRWrist) == "hand_r");
  CHECK(mapped(clip, map.value(), kLKnee) == "L_Calf");
  CHECK(mapped(clip, map.value(), kRHip) == "R_Thigh");
}

TEST_CASE("an unplaceable skeleton is refused with the joints it lacks", "[joint_map]") {
  RawClip clip;
  clip.source = "robot.bvh";
  clip.joint_names = {"base", "link1", "link2"};
  clip.parents = {-1, 0, 1};
  clip.rest.assign(3, Eigen::Vector3d::Zero());
  Result<JointMap> map = resolve_joint_map(clip, std::nullopt);
  REQUIRE_FALSE(map.ok());
  CHECK_THAT(map.error().message, Contains("robot.bvh: cannot place joints spine, neck, head"));
  CHECK_THAT(map.error().message, Contains("l_elbow"));
  CHECK_THAT(map.error().message, Contains("the file's joints are: base, link1, link2"));
}

TEST_CASE("user joint map files", "[joint_map]") {
  const std::string good =
      "# tiny rig\nroot = Hips\nspine = Spine1\nneck = Neck\nhead = Head\n"
      "l_shoulder = LeftArm\nl_elbow = LeftForeArm\nl_wrist = LeftHand\n"
      "r_shoulder = RightArm\nr_elbow = RightForeArm\nr_wrist = RightHand\n"
      "l_hip = LeftUpLeg\nl_knee = LeftLeg\nl_ankle = LeftFoot\n"
      "r_hip = RightUpLeg\nr_knee = RightLeg\nr_ankle = RightFoot\n";
  Result<JointNames> names = parse_joint_map(good, "rig.map");
  REQUIRE(names.ok());
  Result<RawClip> clip = read_bvh(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(clip.ok());
  Result<JointMap> map = resolve_joint_map(clip.value(), names.value());
  REQUIRE(map.ok());
  CHECK(map.value().origin == "rig.map");
  CHECK(mapped(clip.value(), map.value(), kSpine) == "Spine1");

  Result<JointNames> unknown = parse_joint_map("root = Hips\npelvis = Hips\n", "bad.map");
  REQUIRE_FALSE(unknown.ok());
  CHECK_THAT(unknown.error().message, Contains("bad.map:2: unknown joint 'pelvis'"));
  Result<JointNames> twice = parse_joint_map("root = Hips\nroot = Spine\n", "bad.map");
  REQUIRE_FALSE(twice.ok());
  CHECK_THAT(twice.error().message, Contains("bad.map:2: root is already mapped on line 1"));
  Result<JointNames> partial = parse_joint_map("root = Hips\n", "bad.map");
  REQUIRE_FALSE(partial.ok());
  CHECK_THAT(partial.error().message, Contains("does not give spine, neck"));

  JointNames swapped = names.value();
  std::swap(swapped.names[kLElbow], swapped.names[kLWrist]);
  Result<JointMap> inverted = resolve_joint_map(clip.value(), swapped);
  REQUIRE_FALSE(inverted.ok());
  CHECK_THAT(inverted.error().message, Contains("is not below"));
  JointNames absent = names.value();
  absent.names[kHead] = "Skull";
  Result<JointMap> missing = resolve_joint_map(clip.value(), absent);
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Contains("names joints the file lacks: 'Skull'"));
}

// Left and right as each built-in map reads them are the performer's own: knees bend forward in
// the normalized frames; the same map with its sides swapped mirrors the body and fails this.
// (The Motionbuilder BVH map is checked on ../shared/data, tests/shared.)
TEST_CASE("left and right are the performer's for each built-in map", "[joint_map]") {
  const std::pair<std::string, std::string> clips[] = {
      {"data/cmu/asf-amc/01/01_01.amc", "CMU ASF"}, {"data/cmu/bvh-daz/07_01.bvh", "CMU Daz BVH"}};
  for (const auto& [relative, origin] : clips) {
    const std::string path = test::source_path(relative);
    for (Normalization n : {Normalization::kRetarget, Normalization::kDirections}) {
      ImportOptions o;
      o.normalization = n;
      Result<ImportedClip> clip = import_clip(path, o);
      REQUIRE(clip.ok());
      CHECK(clip.value().skeleton == origin);
      INFO(relative << " " << normalization_name(n));
      CHECK(test::knee_forward_fraction(clip.value().poses) > 0.9);
      // The built-in map with left and right swapped, given as a user map.
      const JointNames* builtin = nullptr;
      for (const JointNames& m : builtin_joint_maps()) {
        if (m.origin == origin) builtin = &m;
      }
      REQUIRE(builtin != nullptr);
      JointNames swapped = *builtin;
      for (const auto& [l, r] : {std::pair{kLShoulder, kRShoulder},
                                 {kLElbow, kRElbow},
                                 {kLWrist, kRWrist},
                                 {kLHip, kRHip},
                                 {kLKnee, kRKnee},
                                 {kLAnkle, kRAnkle}}) {
        std::swap(swapped.names[l], swapped.names[r]);
      }
      o.joint_map = swapped;
      Result<ImportedClip> mirrored = import_clip(path, o);
      REQUIRE(mirrored.ok());
      CHECK(test::knee_forward_fraction(mirrored.value().poses) < 0.1);
    }
  }
}
