#include "eval_agreement_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "posetree/eval/format_agreement.h"
#include "posetree/import/motion_importer.h"

namespace posetree {
namespace {

struct AgreementArgs {
  std::string a, b;
  std::size_t skip_a = 0, skip_b = 0;
  std::string rest_a = "bind", rest_b = "bind";
  std::string normalize = "retarget";
  std::string joint_map_a, joint_map_b;
  double fps = 30;
  double amc_fps = 120;
  bool json = false;
};

Result<ImportedClip> import_one(const std::string& path, std::size_t skip, const std::string& rest,
                                const std::string& map, const AgreementArgs& a) {
  ImportOptions o;
  o.target_fps = a.fps;
  o.amc_fps = a.amc_fps;
  o.skip_frames = skip;
  Result<Normalization> n = parse_normalization(a.normalize);
  if (!n) return n.error();
  o.normalization = n.value();
  Result<RestPose> r = parse_rest_pose(rest);
  if (!r) return r.error();
  o.rest = r.value();
  if (!map.empty()) {
    Result<JointNames> names = read_joint_map_file(map);
    if (!names) return names.error();
    o.joint_map = names.value();
  }
  return import_clip(path, o);
}

nlohmann::json to_json(const FormatAgreement& r, const ImportedClip& a, const ImportedClip& b) {
  nlohmann::json joints = nlohmann::json::object();
  nlohmann::json bones = nlohmann::json::object();
  for (int j = 0; j < kJointCount; ++j) {
    joints[std::string(kJointNames[j])] = {{"mean_m", r.joints[j].mean},
                                           {"max_m", r.joints[j].max}};
    if (j == 0) continue;
    const std::string bone =
        std::string(kJointNames[kJointParent[j]]) + "-" + std::string(kJointNames[j]);
    bones[bone] = {{"median_deg", r.bones[j].median},
                   {"mean_deg", r.bones[j].mean},
                   {"max_deg", r.bones[j].max}};
  }
  return {{"a", {{"file", a.source}, {"skeleton", a.skeleton}, {"frames", r.frames_a}}},
          {"b", {{"file", b.source}, {"skeleton", b.skeleton}, {"frames", r.frames_b}}},
          {"frames", r.frames},
          {"mean_m", r.mean},
          {"max_m", r.max},
          {"joints", joints},
          {"bones", bones}};
}

void print_table(const FormatAgreement& r, const ImportedClip& a, const ImportedClip& b) {
  std::printf("a: %s (%s, %zu frames)\nb: %s (%s, %zu frames)\n", a.source.c_str(),
              a.skeleton.c_str(), r.frames_a, b.source.c_str(), b.skeleton.c_str(), r.frames_b);
  std::printf("%zu frames compared: mean joint error %.2f cm, max %.2f cm\n\n", r.frames,
              100 * r.mean, 100 * r.max);
  std::printf("%-11s %9s %9s   %-22s %8s %8s %8s\n", "joint", "mean cm", "max cm", "bone",
              "median°", "mean°", "max°");
  for (int j = 0; j < kJointCount; ++j) {
    std::printf("%-11s %9.2f %9.2f", std::string(kJointNames[j]).c_str(), 100 * r.joints[j].mean,
                100 * r.joints[j].max);
    if (j > 0) {
      const std::string bone =
          std::string(kJointNames[kJointParent[j]]) + "-" + std::string(kJointNames[j]);
      std::printf("   %-22s %8.2f %8.2f %8.2f", bone.c_str(), r.bones[j].median, r.bones[j].mean,
                  r.bones[j].max);
    }
    std::printf("\n");
  }
}

int run(const AgreementArgs& a) {
  Result<ImportedClip> ca = import_one(a.a, a.skip_a, a.rest_a, a.joint_map_a, a);
  if (!ca) {
    std::fprintf(stderr, "error: %s\n", ca.error().message.c_str());
    return 1;
  }
  Result<ImportedClip> cb = import_one(a.b, a.skip_b, a.rest_b, a.joint_map_b, a);
  if (!cb) {
    std::fprintf(stderr, "error: %s\n", cb.error().message.c_str());
    return 1;
  }
  const FormatAgreement r = compare_poses(ca.value().poses, cb.value().poses);
  if (r.frames == 0) {
    std::fprintf(stderr, "error: no frames to compare\n");
    return 1;
  }
  if (a.json) {
    std::cout << to_json(r, ca.value(), cb.value()).dump(2) << "\n";
  } else {
    print_table(r, ca.value(), cb.value());
  }
  return 0;
}

}  // namespace

void add_eval_agreement_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<AgreementArgs>();
  CLI::App* cmd = app.add_subcommand(
      "agreement", "Compare two files of the same take after normalization: per joint, per bone");
  cmd->add_option("a", args->a, "First motion file (.bvh, .amc, .fbx, .glb, .gltf)")->required();
  cmd->add_option("b", args->b, "Second motion file of the same take")->required();
  cmd->add_option("--skip-a", args->skip_a, "Leading frames of a to drop (a BVH's added T-pose)");
  cmd->add_option("--skip-b", args->skip_b, "Leading frames of b to drop");
  cmd->add_option("--rest-a", args->rest_a, "Rest pose of a: bind, first-frame")
      ->capture_default_str();
  cmd->add_option("--rest-b", args->rest_b, "Rest pose of b: bind, first-frame")
      ->capture_default_str();
  cmd->add_option("--joint-map-a", args->joint_map_a, "Joint map file for a");
  cmd->add_option("--joint-map-b", args->joint_map_b, "Joint map file for b");
  cmd->add_option("--normalize", args->normalize, "retarget (default), rest or directions")
      ->capture_default_str();
  cmd->add_option("--fps", args->fps, "Frame rate both are compared at")->capture_default_str();
  cmd->add_option("--amc-fps", args->amc_fps, "Frame rate of AMC files")->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the report as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run(*args); });
}

}  // namespace posetree
