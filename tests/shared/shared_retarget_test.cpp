// Retargeting and scene import on ../shared/data: the same take from different rigs and formats
// agrees after normalization (README, "Cross-format agreement"); skipped when the data is absent.
#include <catch2/catch.hpp>

#include "import_support.h"
#include "posetree/eval/format_agreement.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;

namespace {

ImportedClip import_as(const std::string& path, std::size_t skip,
                       Normalization n = Normalization::kRetarget, double fps = 30) {
  ImportOptions options;
  options.skip_frames = skip;
  options.normalization = n;
  options.target_fps = fps;
  return test::imported(path, options);
}

FormatAgreement agree(const ImportedClip& a, const ImportedClip& b) {
  REQUIRE(a.poses.size() == b.poses.size());
  return compare_poses(a.poses, b.poses);
}

}  // namespace

TEST_CASE("shared: 02_01 from ASF/AMC and from the Daz BVH agree once retargeted", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  const FormatAgreement r = agree(import_as(dir + "/asf-amc/02/02_01.amc", 0),
                                  import_as(dir + "/bvh-daz/02/02_01.bvh", 1));
  INFO("mean " << r.mean << " max " << r.max);
  // 2.91 cm (the target: under 3 cm), from 9.64 cm keeping directions and 3.72 cm
  // placing bones alone; the chains' reach takes knees and ankles from 5.5-6.1 cm to 3.3-3.8 cm.
  CHECK(r.mean < 0.030);
  for (int j : {kLKnee, kLAnkle, kRKnee, kRAnkle}) CHECK(r.joints[j].mean < 0.040);
  // The hands on the forearm's axis: 5.2 cm, from 6.2-6.5 cm.
  for (int j : {kLWrist, kRWrist}) CHECK(r.joints[j].mean < 0.055);
  // Keeping directions, the Daz rest layout shows in every frame (the 9.6 cm).
  const FormatAgreement kept =
      agree(import_as(dir + "/asf-amc/02/02_01.amc", 0, Normalization::kDirections),
            import_as(dir + "/bvh-daz/02/02_01.bvh", 1, Normalization::kDirections));
  INFO("directions: mean " << kept.mean);
  CHECK(kept.mean > 0.08);
  CHECK(r.bones[kLHip].median < kept.bones[kLHip].median / 4);
  CHECK(r.bones[kLShoulder].median < kept.bones[kLShoulder].median / 2);
}

TEST_CASE("shared: 01_01 from ASF/AMC and from the Motionbuilder BVH, retargeted", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  const FormatAgreement r =
      agree(import_as(dir + "/asf-amc/01/01_01.amc", 0), import_as(dir + "/bvh-mb/01_01.bvh", 1));
  const FormatAgreement kept =
      agree(import_as(dir + "/asf-amc/01/01_01.amc", 0, Normalization::kDirections),
            import_as(dir + "/bvh-mb/01_01.bvh", 1, Normalization::kDirections));
  INFO("retarget mean " << r.mean << " max " << r.max << "; directions mean " << kept.mean
                        << " max " << kept.max);
  // Better than keeping directions (1.07 cm mean, 3.0 cm worst): 0.84 cm, the trunk's reach
  // bridging the thorax bone the BVH lacks.
  CHECK(r.mean <= kept.mean + 1e-4);
  CHECK(r.mean < 0.0090);
  CHECK(r.max <= kept.max + 1e-4);
  for (int j : {kLKnee, kLAnkle, kRKnee, kRAnkle}) CHECK(r.joints[j].max < 1e-4);
}

TEST_CASE("shared: the same take from BVH and from FBX or glTF agrees within 1 mm", "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  const std::pair<std::string, std::string> takes[] = {
      {"/bvh-mb/01_01.bvh", "/fbx-blender/01_01"}, {"/bvh-daz/02/02_01.bvh", "/fbx-blender/02_01"}};
  for (const auto& [bvh, scene] : takes) {
    for (Normalization n : {Normalization::kRetarget, Normalization::kDirections}) {
      for (std::size_t skip : {std::size_t{0}, std::size_t{1}}) {
        const ImportedClip b = import_as(dir + bvh, skip, n);
        for (const char* ext : {".fbx", ".glb"}) {
          const ImportedClip s = import_as(dir + scene + ext, skip, n);
          CHECK(s.skeleton == b.skeleton);
          // Blender's FBX bake keys one frame past the BVH's last (its scene's end); GLB does not.
          CHECK(s.source_frames == b.source_frames + (std::string(ext) == ".fbx" ? 1 : 0));
          CHECK(s.source_fps == b.source_fps);
          const FormatAgreement r = agree(b, s);
          INFO(scene << ext << " " << normalization_name(n) << " skip " << skip << ": max "
                     << r.max);
          CHECK(r.max < 0.001);
        }
      }
    }
  }
}

TEST_CASE("shared: left and right are the performer's for the Motionbuilder map and scenes",
          "[shared]") {
  const std::string dir = test::shared_data_or_skip() + "/cmu";
  for (const char* file : {"/bvh-mb/01_01.bvh", "/bvh-mb/01_03.bvh", "/fbx-blender/01_01.fbx",
                           "/fbx-blender/01_01.glb", "/fbx-blender/02_01.glb"}) {
    const ImportedClip clip = import_as(dir + file, 1);
    INFO(file << " " << clip.skeleton);
    CHECK(test::knee_forward_fraction(clip.poses) > 0.9);
  }
}
