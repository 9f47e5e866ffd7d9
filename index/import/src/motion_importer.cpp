#include "posetree/import/motion_importer.h"

#include <algorithm>
#include <filesystem>
#include <set>

#include "posetree/core/posed_skeleton.h"
#include "posetree/core/resampler.h"
#include "posetree/core/text_input.h"
#include "posetree/import/asf_amc_reader.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/scene_reader.h"

namespace fs = std::filesystem;

namespace posetree {
namespace {

bool has_extension(const fs::path& p, std::string_view ext) {
  return iequals(p.extension().string(), ext);
}

bool is_motion_file(const fs::path& p) {
  return has_extension(p, ".bvh") || has_extension(p, ".amc") || is_scene_file(p.string());
}

// A read clip and how many of its frames are still to be skipped.
struct SourceClip {
  RawClip clip;
  std::size_t skip = 0;
  std::int64_t source_frames = 0;
  double source_fps = 0;
};

Result<SourceClip> read_source_clip(const std::string& path, const ImportOptions& options) {
  if (is_scene_file(path)) {
    // Sampled at the target rate from the first kept key frame after frame 0, the first key.
    Result<SceneClip> scene = read_scene(path, options.target_fps, options.skip_frames);
    if (!scene) return scene.error();
    const auto keys = static_cast<std::int64_t>(scene.value().key_frames);
    const double key_fps = scene.value().key_fps;
    return SourceClip{std::move(scene.value().clip), 1, keys, key_fps};
  }
  Result<RawClip> raw = read_raw_clip(path, options);
  if (!raw) return raw.error();
  const auto frames = static_cast<std::int64_t>(raw.value().frame_count());
  const double fps = raw.value().fps;
  return SourceClip{std::move(raw.value()), options.skip_frames, frames, fps};
}

}  // namespace

Result<RawClip> read_raw_clip(const std::string& path, const ImportOptions& options) {
  if (is_scene_file(path))
    return Error{path +
                 ": a scene's joints are sampled through assimp, not read as they are; "
                 "give a BVH or AMC file"};
  if (has_extension(path, ".bvh")) return read_bvh(path);
  std::string asf_path = options.asf_path;
  if (asf_path.empty()) {
    Result<std::string> found = find_asf_beside(path);
    if (!found) return found.error();
    asf_path = found.value();
  }
  Result<AsfSkeleton> asf = read_asf(asf_path);
  if (!asf) return asf.error();
  return read_amc(path, asf.value(), options.amc_fps);
}

Result<std::vector<std::string>> find_motion_files(const std::vector<std::string>& inputs) {
  std::vector<std::string> files;
  for (const std::string& input : inputs) {
    std::error_code ec;
    const fs::file_status st = fs::status(input, ec);
    if (ec || !fs::exists(st)) return Error{input + ": no such file or folder"};
    if (fs::is_directory(st)) {
      std::vector<std::string> found;
      fs::recursive_directory_iterator it(input, fs::directory_options::skip_permission_denied, ec);
      for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (it->is_regular_file(ec) && is_motion_file(it->path()))
          found.push_back(it->path().string());
      }
      if (ec) return Error{input + ": cannot list folder: " + ec.message()};
      if (found.empty())
        return Error{input +
                     ": no motion files (.bvh, .amc, .fbx, .glb, .gltf, .dae) in this folder"};
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (is_motion_file(input)) {
      files.push_back(input);
    } else if (has_extension(input, ".asf")) {
      return Error{input +
                   ": give the .amc motion files; their .asf is found beside them or "
                   "given with --asf"};
    } else {
      return Error{input + ": not a motion file (.bvh, .amc, .fbx, .glb, .gltf, .dae)"};
    }
  }
  return files;
}

Result<std::string> find_asf_beside(const std::string& amc_path) {
  const fs::path amc(amc_path);
  const fs::path dir = amc.parent_path().empty() ? fs::path(".") : amc.parent_path();
  const std::string stem = amc.stem().string();
  std::vector<fs::path> tried;
  const std::size_t underscore = stem.find('_');
  if (underscore != std::string::npos) tried.push_back(dir / (stem.substr(0, underscore) + ".asf"));
  tried.push_back(dir / (stem + ".asf"));
  std::error_code ec;
  for (const fs::path& p : tried) {
    if (fs::is_regular_file(p, ec)) return p.string();
  }
  std::vector<fs::path> any;
  for (fs::directory_iterator it(dir, ec); !ec && it != fs::directory_iterator();
       it.increment(ec)) {
    if (has_extension(it->path(), ".asf")) any.push_back(it->path());
  }
  if (any.size() == 1) return any[0].string();
  std::string names;
  for (const fs::path& p : tried) names += (names.empty() ? "" : ", ") + p.filename().string();
  return Error{amc_path + ": no ASF skeleton found beside it (tried " + names +
               (any.size() > 1 ? "; the folder holds several" : "") + "); give --asf FILE"};
}

Result<ImportedClip> import_clip(const std::string& path, const ImportOptions& options) {
  Result<SourceClip> source = read_source_clip(path, options);
  if (!source) return source.error();
  const RawClip& clip = source.value().clip;
  const std::size_t skip = source.value().skip;
  Result<JointMap> map = resolve_joint_map(clip, options.joint_map);
  if (!map) return map.error();
  Status bones = check_rest_bones(clip, map.value());
  if (!bones) return bones.error();
  if (skip >= clip.frame_count()) {
    return Error{path + ": no frames left after skipping " + std::to_string(skip) + " of " +
                 std::to_string(clip.frame_count())};
  }
  ImportedClip out;
  out.name = fs::path(path).stem().string();
  out.source = path;
  out.skeleton = map.value().origin;
  out.up = options.up ? *options.up : detect_up_axis(clip, map.value());
  out.source_frames = source.value().source_frames;
  out.source_fps = source.value().source_fps;
  const Eigen::Matrix3d up = rotation_to_y_up(out.up);
  const bool retarget = options.normalization != Normalization::kDirections;
  const bool all = options.normalization == Normalization::kRest;
  const JointTrack track =
      resample(retarget ? retarget_joints(clip, map.value(), up, skip, options.rest, all)
                        : extract_joints(clip, map.value(), up, skip),
               options.target_fps);
  // A bone that interpolation shrank to nothing takes its rest direction.
  std::array<double, kPoseFloats> fallback = standard_tpose();
  if (!retarget) {
    for (int j = 0; j < kJointCount; ++j) {
      const Eigen::Vector3d r = up * clip.rest[map.value().index[j]];
      for (int k = 0; k < 3; ++k) fallback[3 * j + k] = r[k];
    }
  }
  out.poses.resize(track.xyz.size());
  FacingState facing;
  for (std::size_t f = 0; f < track.frame_count(); ++f) {
    normalize_frame(&track.xyz[f * kPoseFloats], fallback.data(), facing,
                    &out.poses[f * kPoseFloats]);
  }
  return out;
}

Result<ImportReport> import_motions(const std::vector<std::string>& inputs,
                                    const ImportOptions& options) {
  if (!(options.target_fps >= 1 && options.target_fps <= 1000)) {
    return Error{"--fps must be between 1 and 1000"};
  }
  Result<std::vector<std::string>> files = find_motion_files(inputs);
  if (!files) return files.error();
  ImportReport report;
  std::set<std::string> names;
  for (const std::string& path : files.value()) {
    Result<ImportedClip> clip = import_clip(path, options);
    if (!clip) {
      if (!options.skip_bad) return clip.error();
      report.skipped.push_back({path, clip.error().message});
      continue;
    }
    ImportedClip& c = clip.value();
    // Clip names are file stems; a repeated stem gets "~2", "~3", ...
    std::string name = c.name;
    for (int k = 2; names.count(name); ++k) name = c.name + "~" + std::to_string(k);
    names.insert(name);
    ClipRecord record;
    record.name = name;
    record.source = c.source;
    record.first_frame = report.poses.frame_count();
    record.frame_count = static_cast<std::int64_t>(c.poses.size() / kPoseFloats);
    record.fps = options.target_fps;
    report.poses.clips.push_back(record);
    report.poses.poses.insert(report.poses.poses.end(), c.poses.begin(), c.poses.end());
    report.source_frames += c.source_frames;
    ++report.skeletons[c.skeleton];
  }
  if (report.poses.clips.empty()) {
    return Error{"no clip could be imported (" + std::to_string(report.skipped.size()) +
                 " files skipped; first: " + report.skipped.front().reason + ")"};
  }
  return report;
}

}  // namespace posetree
