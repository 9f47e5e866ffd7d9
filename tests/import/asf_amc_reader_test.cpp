#include <catch2/catch.hpp>

#include "posetree/import/asf_amc_reader.h"
#include "test_support.h"

using namespace posetree;

namespace {

// Root, bone "a" (axis rotated 90 about Y, dof rx), its child "b" (no dof).
constexpr char kTinyAsf[] = R"(:version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name a
     direction 1 0 0
     length 2
     axis 0 90 0 XYZ
    dof rx
    limits (-180 180)
  end
  begin
     id 2
     name b
     direction 1 0 0
     length 1
     axis 0 0 0 XYZ
  end
:hierarchy
  begin
    root a
    a b
  end
)";

Eigen::Vector3d at(const RawClip& clip, std::size_t frame, const std::string& name) {
  const int j = clip.find_joint(name);
  REQUIRE(j >= 0);
  return clip.position(frame, static_cast<std::size_t>(j));
}

}  // namespace

TEST_CASE("ASF of CMU subject 01: units, root order, bones, dofs", "[asf]") {
  Result<AsfSkeleton> asf = read_asf(test::source_path("data/cmu/asf-amc/01/01.asf"));
  REQUIRE(asf.ok());
  const AsfSkeleton& s = asf.value();
  CHECK(s.bones.size() == 30);
  CHECK(s.length_unit == 0.45);
  CHECK(s.degrees);
  CHECK(s.root_order == std::vector<AsfDof>{AsfDof::kTx, AsfDof::kTy, AsfDof::kTz, AsfDof::kRx,
                                            AsfDof::kRy, AsfDof::kRz});
  const AsfBone& radius = s.bones[s.find_bone("lradius")];
  CHECK(radius.dofs == std::vector<AsfDof>{AsfDof::kRx});
  CHECK(radius.length == 3.48356);
  CHECK(s.bones[s.find_bone("lhand")].dofs == std::vector<AsfDof>{AsfDof::kRx, AsfDof::kRz});
  CHECK(s.bones[s.find_bone("lfemur")].parent == s.find_bone("lhipjoint"));
  for (std::size_t b = 0; b < s.bones.size(); ++b) CHECK(s.bones[b].parent < static_cast<int>(b));
}

TEST_CASE("AMC 01_01: frame count and first-frame root position", "[amc]") {
  Result<AsfSkeleton> asf = read_asf(test::source_path("data/cmu/asf-amc/01/01.asf"));
  REQUIRE(asf.ok());
  Result<RawClip> clip =
      read_amc(test::source_path("data/cmu/asf-amc/01/01_01.amc"), asf.value(), 120);
  REQUIRE(clip.ok());
  const RawClip& c = clip.value();
  CHECK(c.frame_count() == 2751);
  CHECK(c.fps == 120);
  CHECK(c.joint_count() == 1 + 30 + 7);  // root, 30 bone starts, 7 leaf ends
  const Eigen::Vector3d root = at(c, 0, "root");
  CHECK(root.x() == Approx(9.37216));
  CHECK(root.y() == Approx(17.8693));
  CHECK(root.z() == Approx(-17.3198));
  // The hip joint hangs below the root by lhipjoint's fixed length.
  CHECK((at(c, 0, "lfemur") - root).norm() == Approx(2.40479));
}

TEST_CASE("AMC forward kinematics: C M C^-1 per bone and the root's rotation order", "[amc]") {
  Result<AsfSkeleton> asf = parse_asf(kTinyAsf, "tiny.asf");
  REQUIRE(asf.ok());
  const std::string amc =
      ":FULLY-SPECIFIED\n:DEGREES\n"
      "1\nroot 0 0 0 0 0 0\na 0\n"
      "2\nroot 1 2 3 0 0 0\na 90\n"
      "3\nroot 0 0 0 90 90 0\na 0\n";
  Result<RawClip> clip = parse_amc(amc, "tiny.amc", asf.value(), 120);
  REQUIRE(clip.ok());
  const RawClip& c = clip.value();
  REQUIRE(c.frame_count() == 3);
  CHECK((at(c, 0, "b") - Eigen::Vector3d(2, 0, 0)).norm() < 1e-12);
  CHECK((at(c, 0, "b_end") - Eigen::Vector3d(3, 0, 0)).norm() < 1e-12);
  // rx of "a" turns about its local x axis, which the axis 0 90 0 maps to global -z.
  CHECK((at(c, 1, "root") - Eigen::Vector3d(1, 2, 3)).norm() < 1e-12);
  CHECK((at(c, 1, "b") - Eigen::Vector3d(1, 0, 3)).norm() < 1e-12);
  CHECK((at(c, 1, "b_end") - Eigen::Vector3d(1, -1, 3)).norm() < 1e-12);
  // Root rotations about fixed axes in order: first rx 90 (no effect on +x), then ry 90.
  CHECK((at(c, 2, "b") - Eigen::Vector3d(0, 0, -2)).norm() < 1e-12);
}
