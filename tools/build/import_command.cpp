#include "import_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "normalization_options.h"
#include "posetree/core/process_stats.h"
#include "posetree/import/motion_importer.h"

namespace posetree {
namespace {

struct ImportArgs {
  std::vector<std::string> inputs;
  std::string out;
  std::string clips;
  std::string asf;
  std::string joint_map;
  std::string up;
  double fps = 30;
  double amc_fps = 120;
  std::size_t skip_frames = 0;
  bool skip_bad = false;
  bool json = false;
  Normalization normalization = Normalization::kDirections;
  RestPose rest = RestPose::kBind;
};

nlohmann::json summary_json(const ImportReport& r, const ImportArgs& a, double seconds) {
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedFile& s : r.skipped)
    skipped.push_back({{"file", s.path}, {"reason", s.reason}});
  return {{"clips", r.poses.clips.size()},
          {"frames", r.poses.frame_count()},
          {"fps", a.fps},
          {"source_frames", r.source_frames},
          {"skeletons", r.skeletons},
          {"skipped", skipped},
          {"seconds", seconds},
          {"source_frames_per_second", seconds > 0 ? r.source_frames / seconds : 0.0},
          {"peak_rss_mib", peak_rss_mib()},
          {"out", a.out},
          {"clips_csv", a.clips}};
}

void print_summary(const ImportReport& r, const ImportArgs& a, double seconds) {
  std::printf("imported %zu clips: %lld frames at %g fps (%lld source frames) in %.2f s\n",
              r.poses.clips.size(), static_cast<long long>(r.poses.frame_count()), a.fps,
              static_cast<long long>(r.source_frames), seconds);
  std::printf("skeletons:");
  for (const auto& [name, count] : r.skeletons) std::printf(" %s (%d clips)", name.c_str(), count);
  std::printf("\n");
  if (!a.out.empty()) {
    std::printf("wrote %s (%lld x 16 x 3 float32)\n", a.out.c_str(),
                static_cast<long long>(r.poses.frame_count()));
  }
  if (!a.clips.empty()) std::printf("wrote %s\n", a.clips.c_str());
}

int run_import(const ImportArgs& a) {
  const Stopwatch clock;
  ImportOptions options;
  options.target_fps = a.fps;
  options.amc_fps = a.amc_fps;
  options.asf_path = a.asf;
  options.skip_frames = a.skip_frames;
  options.skip_bad = a.skip_bad;
  options.normalization = a.normalization;
  options.rest = a.rest;
  if (!a.joint_map.empty()) {
    Result<JointNames> map = read_joint_map_file(a.joint_map);
    if (!map) {
      std::fprintf(stderr, "error: %s\n", map.error().message.c_str());
      return 1;
    }
    options.joint_map = map.value();
  }
  if (!a.up.empty()) {
    Result<UpAxis> up = parse_up_axis(a.up);
    if (!up) {
      std::fprintf(stderr, "error: %s\n", up.error().message.c_str());
      return 1;
    }
    options.up = up.value();
  }
  Result<ImportReport> report = import_motions(a.inputs, options);
  if (!report) {
    std::fprintf(stderr, "error: %s\n", report.error().message.c_str());
    return 1;
  }
  for (const SkippedFile& s : report.value().skipped) {
    std::fprintf(stderr, "skipped %s: %s\n", s.path.c_str(), s.reason.c_str());
  }
  Status written = write_pose_set(report.value().poses, a.out, a.clips);
  if (!written) {
    std::fprintf(stderr, "error: %s\n", written.error().message.c_str());
    return 1;
  }
  if (a.json) {
    std::cout << summary_json(report.value(), a, clock.seconds()).dump(2) << "\n";
  } else {
    print_summary(report.value(), a, clock.seconds());
  }
  return 0;
}

}  // namespace

void add_import_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* cmd = app.add_subcommand("import",
                                     "Read BVH, ASF/AMC, FBX and glTF clips (files or folders, "
                                     "recursively) into normalized poses");
  cmd->add_option("inputs", args->inputs,
                  "Motion files (.bvh, .amc, .fbx, .glb, .gltf, .dae) or folders")
      ->required();
  cmd->add_option("--out", args->out, "Write the poses here (N x 16 x 3 float32 .npy)");
  cmd->add_option("--clips", args->clips, "Write the clip table here (CSV)");
  cmd->add_option("--fps", args->fps, "Target frame rate")->capture_default_str();
  cmd->add_option("--amc-fps", args->amc_fps, "Frame rate of AMC files")->capture_default_str();
  cmd->add_option("--asf", args->asf, "ASF skeleton for every AMC (default: found beside each)");
  cmd->add_option("--joint-map", args->joint_map, "Joint map file for other skeletons (README)");
  cmd->add_option("--up", args->up, "Source up axis: x, y, z, -x, -y, -z (default: detected)");
  cmd->add_option("--skip-frames", args->skip_frames, "Drop this many leading frames of each clip");
  add_normalization_options(cmd, args->normalization, args->rest);
  cmd->add_flag("--skip-bad", args->skip_bad, "Import the other files when one is bad; list it");
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run_import(*args); });
}

}  // namespace posetree
