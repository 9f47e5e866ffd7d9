// Tests over the larger CMU data in ../shared/data; each is skipped (exit 77) when it is absent.
#include <catch2/catch.hpp>

#include <cmath>

#include "import_support.h"
#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;

namespace {

ImportedClip import_at(const std::string& path, double fps, std::size_t skip) {
  ImportOptions options;
  options.target_fps = fps;
  options.skip_frames = skip;
  return test::imported(path, options);
}

float joint_distance(const float* a, const float* b, int j) {
  return std::sqrt(std::pow(a[3 * j] - b[3 * j], 2.0f) +
                   std::pow(a[3 * j + 1] - b[3 * j + 1], 2.0f) +
                   std::pow(a[3 * j + 2] - b[3 * j + 2], 2.0f));
}

// Angle in degrees between bone j of two poses.
double bone_angle(const float* a, const float* b, int j) {
  const int p = kJointParent[j];
  double dot = 0;
  for (int k = 0; k < 3; ++k) dot += (a[3 * j + k] - a[3 * p + k]) * (b[3 * j + k] - b[3 * p + k]);
  const double cos = dot / (kStandardBoneLength[j] * kStandardBoneLength[j]);
  return std::acos(std::clamp(cos, -1.0, 1.0)) * 180 / 3.14159265358979;
}

}  // namespace

TEST_CASE("shared: parser values of the Motionbuilder BVH 01_01", "[shared]") {
  const std::string path = test::shared_data_or_skip() + "/cmu/bvh-mb/01_01.bvh";
  Result<std::string> text = read_text_file(path);
  REQUIRE(text.ok());
  Result<BvhFile> bvh = parse_bvh(text.value(), path);
  REQUIRE(bvh.ok());
  CHECK(bvh.value().frame_count == 2752);
  CHECK(bvh.value().frame_time == 0.0083333);
  CHECK(bvh.value().channel_count == 96);  // Hips 6 + 30 joints x 3
  CHECK(bvh.value().values[0] == 9.3722);
  CHECK(bvh.value().values[96 + 1] == 17.8693);
}

// The BVH conversions start with an added T-pose: skip it to align with the AMC frames.
TEST_CASE("shared: 01_01 from ASF/AMC and from the Motionbuilder BVH agree", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  for (double fps : {120.0, 30.0}) {
    const ImportedClip amc = import_at(dir + "/asf-amc/01/01_01.amc", fps, 0);
    const ImportedClip bvh = import_at(dir + "/bvh-mb/01_01.bvh", fps, 1);
    CHECK(bvh.skeleton == "CMU Motionbuilder BVH");
    REQUIRE(amc.poses.size() == bvh.poses.size());
    float worst = 0;
    float worst_leg = 0;
    for (std::size_t f = 0; f < amc.poses.size() / kPoseFloats; ++f) {
      for (int j = 0; j < kJointCount; ++j) {
        const float d = joint_distance(&amc.poses[f * kPoseFloats], &bvh.poses[f * kPoseFloats], j);
        worst = std::max(worst, d);
        if (j >= kLHip) worst_leg = std::max(worst_leg, d);
      }
    }
    // Legs: the same bones, only the BVH's 4-5 printed digits differ. Upper body: the BVH
    // collapses the ASF's thorax bone, so the chest-neck direction differs (see README).
    CHECK(worst_leg < 1e-5f);
    CHECK(worst < 0.031f);
  }
}

TEST_CASE("shared: 02_01 from ASF/AMC and from the Daz BVH agree in limb directions", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  const ImportedClip amc = import_at(dir + "/asf-amc/02/02_01.amc", 120, 0);
  const ImportedClip daz = import_at(dir + "/bvh-daz/02/02_01.bvh", 120, 1);
  CHECK(daz.skeleton == "CMU Daz BVH");
  REQUIRE(amc.poses.size() == daz.poses.size());
  const std::size_t frames = amc.poses.size() / kPoseFloats;
  // The Daz rig places hips, shoulders and hands differently at rest, so rigid bones
  // (root-hip, neck-shoulder) differ by a constant; bones that move with the take agree.
  for (int j : {kLElbow, kRElbow, kLKnee, kRKnee, kLAnkle, kRAnkle, kSpine}) {
    std::vector<double> angles;
    for (std::size_t f = 0; f < frames; ++f) {
      angles.push_back(bone_angle(&amc.poses[f * kPoseFloats], &daz.poses[f * kPoseFloats], j));
    }
    std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
    INFO(kJointNames[j] << " median angle " << angles[angles.size() / 2]);
    CHECK(angles[angles.size() / 2] < 10.0);
  }
}

TEST_CASE("shared: invariants on every frame of every shared file", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  // Both the default and retargeting, whose chains are solved per frame.
  ImportOptions options;
  options.normalization = GENERATE(Normalization::kDirections, Normalization::kRetarget);
  INFO(normalization_name(options.normalization));
  Result<ImportReport> report = import_motions({dir}, options);
  REQUIRE(report.ok());
  const PoseSet& set = report.value().poses;
  CHECK(set.clips.size() == 28 + 2 + 58 + 4);  // AMC, Motionbuilder BVH, Daz BVH, FBX and GLB
  CHECK(report.value().skipped.empty());
  std::int64_t bad_bones = 0;
  std::int64_t bad_frames = 0;
  for (std::int64_t f = 0; f < set.frame_count(); ++f) {
    const float* p = &set.poses[f * kPoseFloats];
    bool ok = p[0] == 0 && p[1] == 0 && p[2] == 0;
    for (int k = 0; k < kPoseFloats; ++k) ok = ok && std::isfinite(p[k]);
    ok = ok && std::abs(p[3 * kLHip + 2] - p[3 * kRHip + 2]) < 1e-6f && p[3 * kLHip] > p[3 * kRHip];
    for (int j = 1; j < kJointCount; ++j) {
      const int q = kJointParent[j];
      const double len = std::sqrt(std::pow(p[3 * j] - p[3 * q], 2.0) +
                                   std::pow(p[3 * j + 1] - p[3 * q + 1], 2.0) +
                                   std::pow(p[3 * j + 2] - p[3 * q + 2], 2.0));
      if (std::abs(len - kStandardBoneLength[j]) > 1e-6) ++bad_bones;
    }
    if (!ok) ++bad_frames;
  }
  INFO(set.frame_count() << " frames");
  CHECK(set.frame_count() > 25000);
  CHECK(bad_frames == 0);
  CHECK(bad_bones == 0);
}
