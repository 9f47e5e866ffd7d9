// The import stage's product: normalized poses of all clips plus the table of clips.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/core/skeleton16.h"

namespace posetree {

// One clip's place in the pose array.
struct ClipRecord {
  std::string name;
  std::string source;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  double fps = 0;
};

struct PoseSet {
  std::vector<float> poses;  // frames x 16 x 3
  std::vector<ClipRecord> clips;
  std::int64_t frame_count() const { return static_cast<std::int64_t>(poses.size() / kPoseFloats); }
};

// clips.csv: header "name,source,first_frame,frame_count,fps", RFC 4180 quoting.
std::string format_clips_csv(const std::vector<ClipRecord>& clips);
Result<std::vector<ClipRecord>> parse_clips_csv(std::string_view text, const std::string& path);
Result<std::vector<ClipRecord>> read_clips_csv(const std::string& path);

// Writes poses.npy (N x 16 x 3 float32) and/or clips.csv atomically; empty paths are skipped.
// Both are composed before either is written, so a failure leaves the previous files whole.
Status write_pose_set(const PoseSet& set, const std::string& poses_path,
                      const std::string& clips_path);

// Reads an N x 16 x 3 float32 poses.npy; refuses other shapes and NaN or infinite values.
Result<std::vector<float>> read_poses_npy(const std::string& path);

// Reads exemplars.npy: sorted distinct int64 frame indices, each below frame_count.
Result<std::vector<std::int64_t>> read_exemplars_npy(const std::string& path,
                                                     std::int64_t frame_count);

// Reads poses.npy and clips.csv and checks that the clips tile the poses exactly.
Result<PoseSet> read_pose_set(const std::string& poses_path, const std::string& clips_path);

}  // namespace posetree
