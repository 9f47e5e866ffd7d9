#include <catch2/catch.hpp>

#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

Eigen::Vector3d joint_at(const RawClip& clip, std::size_t frame, const std::string& name) {
  const int j = clip.find_joint(name);
  REQUIRE(j >= 0);
  return clip.position(frame, static_cast<std::size_t>(j));
}

void require_near(const Eigen::Vector3d& got, const Eigen::Vector3d& want) {
  INFO("got " << got.transpose() << " want " << want.transpose());
  REQUIRE((got - want).norm() < 1e-9);
}

}  // namespace

TEST_CASE("BVH hierarchy, channels and motion values of the tiny fixture", "[bvh]") {
  const std::string path = test::source_path("tests/fixtures/mixamo_tiny.bvh");
  Result<std::string> text = read_text_file(path);
  REQUIRE(text.ok());
  Result<BvhFile> bvh = parse_bvh(text.value(), path);
  REQUIRE(bvh.ok());
  const BvhFile& f = bvh.value();
  CHECK(f.frame_count == 3);
  CHECK(f.channel_count == 75);
  CHECK(f.frame_time == Approx(0.0416667));
  CHECK(f.joints.size() == 27);  // 22 joints + 5 End Sites
  CHECK(f.joints[0].name == "Hips");
  CHECK(f.joints[0].channels == std::vector<BvhChannel>{BvhChannel::kXpos, BvhChannel::kYpos,
                                                        BvhChannel::kZpos, BvhChannel::kZrot,
                                                        BvhChannel::kXrot, BvhChannel::kYrot});
  CHECK(f.joints[6].name == "Head_end");
  CHECK(f.joints[6].end_site);
  CHECK(f.values[1] == 100.0);
  CHECK(f.values[75 + 5] == 90.0);  // frame 1, Hips Yrotation
}

TEST_CASE("BVH forward kinematics: rotation order, root motion, position channels", "[bvh]") {
  Result<RawClip> clip = read_bvh(test::source_path("tests/fixtures/mixamo_tiny.bvh"));
  REQUIRE(clip.ok());
  const RawClip& c = clip.value();
  CHECK(c.fps == 24.0);  // 1 / 0.0416667 snapped
  REQUIRE(c.frame_count() == 3);
  require_near(joint_at(c, 0, "Hips"), {0, 100, 0});
  require_near(joint_at(c, 0, "LeftArm"), {17, 146, 0});
  require_near(joint_at(c, 0, "LeftHand"), {70, 146, 0});
  require_near(joint_at(c, 0, "RightHand"), {-70, 146, 0});
  // Frame 1: the root moved to (10, 100, 20) and turned 90 degrees about Y.
  require_near(joint_at(c, 1, "LeftArm"), {10, 146, 3});
  require_near(joint_at(c, 1, "LeftFoot"), {10, 12, 11});
  // Frame 2: LeftShoulder's Xposition 6 replaces its offset 5; LeftForeArm turns 90 about Z.
  require_near(joint_at(c, 2, "LeftArm"), {18, 146, 0});
  require_near(joint_at(c, 2, "LeftHand"), {46, 171, 0});
  // Rest pose: offsets only.
  require_near(c.rest[c.find_joint("LeftToeBase")], {9, -94, 12});
}

TEST_CASE("BVH of the bundled Daz sample: known counts and first frame", "[bvh]") {
  const std::string path = test::source_path("data/cmu/bvh-daz/07_01.bvh");
  Result<std::string> text = read_text_file(path);
  REQUIRE(text.ok());
  Result<BvhFile> bvh = parse_bvh(text.value(), path);
  REQUIRE(bvh.ok());
  CHECK(bvh.value().frame_count == 317);
  CHECK(bvh.value().frame_time == Approx(0.00833333));
  CHECK(bvh.value().joints[0].name == "hip");
  // 43 joints with channels: hip 6 + 42 x 3.
  CHECK(bvh.value().channel_count == 132);
  CHECK(bvh.value().values[0] == 49.9895);
  CHECK(bvh.value().values[2] == -171.262);
  Result<RawClip> clip = read_bvh(path);
  REQUIRE(clip.ok());
  CHECK(clip.value().fps == 120.0);
  CHECK(clip.value().frame_count() == 317);
}
