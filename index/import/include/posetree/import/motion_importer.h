// The import stage: motion files or folders -> normalized 16-joint poses at one frame rate.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/core/result.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/pose_normalizer.h"
#include "posetree/import/rest_retarget.h"

namespace posetree {

struct ImportOptions {
  double target_fps = 30;
  double amc_fps = 120;                 // AMC files carry no rate; CMU's is 120
  std::string asf_path;                 // skeleton for every AMC; empty: found beside each
  std::optional<JointNames> joint_map;  // user map; empty: built-in maps, then auto-detection
  std::optional<UpAxis> up;             // source up axis; empty: detected per clip
  std::size_t skip_frames = 0;          // leading source frames dropped (e.g. an added T-pose)
  bool skip_bad = false;                // import the rest when a file fails
  Normalization normalization = Normalization::kDirections;
  RestPose rest = RestPose::kBind;  // retargeting's rest pose (first-frame: the file's frame 0)
};

// One clip, normalized.
struct ImportedClip {
  std::string name;
  std::string source;
  std::string skeleton;  // the joint map used
  UpAxis up = UpAxis::kPosY;
  std::int64_t source_frames = 0;
  double source_fps = 0;
  std::vector<float> poses;  // frames x 16 x 3 at ImportOptions::target_fps
};

struct SkippedFile {
  std::string path;
  std::string reason;
};

struct ImportReport {
  PoseSet poses;
  std::vector<SkippedFile> skipped;
  std::int64_t source_frames = 0;
  std::map<std::string, int> skeletons;  // joint map -> number of clips
};

// Every .bvh and .amc file named or inside the named folders (recursively), sorted.
Result<std::vector<std::string>> find_motion_files(const std::vector<std::string>& inputs);

// The ASF an AMC file belongs to: "01.asf" for "01_05.amc", "<stem>.asf", or the folder's only ASF.
Result<std::string> find_asf_beside(const std::string& amc_path);

// A BVH or AMC file's skeleton and frames as the reader gives them (source joints, rate, axes):
// what a stream of a rig's raw joints sends (posetree stream --raw-joints).
Result<RawClip> read_raw_clip(const std::string& path, const ImportOptions& options);

// Reads and normalizes one file.
Result<ImportedClip> import_clip(const std::string& path, const ImportOptions& options);

// Imports every file; stops at the first bad file unless options.skip_bad.
Result<ImportReport> import_motions(const std::vector<std::string>& inputs,
                                    const ImportOptions& options);

}  // namespace posetree
