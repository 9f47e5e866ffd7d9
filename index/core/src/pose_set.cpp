#include "posetree/core/pose_set.h"

#include <cmath>
#include <cstdio>

#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"
#include "posetree/core/text_input.h"

namespace posetree {
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string format_clips_csv(const std::vector<ClipRecord>& clips) {
  std::string out = "name,source,first_frame,frame_count,fps\n";
  char fps[32];
  for (const ClipRecord& c : clips) {
    std::snprintf(fps, sizeof fps, "%.6g", c.fps);
    out += csv_field(c.name) + "," + csv_field(c.source) + "," + std::to_string(c.first_frame) +
           "," + std::to_string(c.frame_count) + "," + fps + "\n";
  }
  return out;
}

Result<std::vector<ClipRecord>> parse_clips_csv(std::string_view text, const std::string& path) {
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string> f;
  if (!lines.next(line) || !split_csv_record(line, f) || f.size() != 5 || f[0] != "name") {
    return Error{where(path, 1) + "expected the header name,source,first_frame,frame_count,fps"};
  }
  std::vector<ClipRecord> clips;
  while (lines.next(line)) {
    if (line.empty()) continue;
    const int n = lines.number();
    if (!split_csv_record(line, f)) return Error{where(path, n) + "unclosed quote"};
    if (f.size() != 5) {
      return Error{where(path, n) + std::to_string(f.size()) + " fields, expected 5"};
    }
    ClipRecord c;
    c.name = f[0];
    c.source = f[1];
    Result<long long> first = parse_count(f[2], 1LL << 40, path, n);
    if (!first) return Error{first.error().message + " (first_frame)"};
    Result<long long> count = parse_count(f[3], 1LL << 40, path, n);
    if (!count) return Error{count.error().message + " (frame_count)"};
    Result<double> fps = parse_finite(f[4], path, n);
    if (!fps) return Error{fps.error().message + " (fps)"};
    if (fps.value() <= 0) return Error{where(path, n) + "fps must be positive"};
    c.first_frame = first.value();
    c.frame_count = count.value();
    c.fps = fps.value();
    clips.push_back(std::move(c));
  }
  return clips;
}

Result<std::vector<ClipRecord>> read_clips_csv(const std::string& path) {
  Result<std::string> text = read_text_file(path);
  if (!text) return text.error();
  return parse_clips_csv(text.value(), path);
}

Status write_pose_set(const PoseSet& set, const std::string& poses_path,
                      const std::string& clips_path) {
  const std::string npy =
      poses_path.empty() ? std::string()
                         : encode_npy_f32({set.frame_count(), kJointCount, 3}, set.poses.data());
  const std::string csv = clips_path.empty() ? std::string() : format_clips_csv(set.clips);
  if (!poses_path.empty()) {
    Status s = write_file_atomically(poses_path, npy);
    if (!s) return s;
  }
  if (!clips_path.empty()) return write_file_atomically(clips_path, csv);
  return Ok{};
}

Result<std::vector<float>> read_poses_npy(const std::string& path) {
  Result<NpyArray<float>> poses = read_npy_f32(path);
  if (!poses) return poses.error();
  const std::vector<std::int64_t>& shape = poses.value().shape;
  if (shape.size() != 3 || shape[1] != kJointCount || shape[2] != 3) {
    return Error{path + ": poses must have shape (N, 16, 3)"};
  }
  const std::vector<float>& data = poses.value().data;
  for (std::size_t i = 0; i < data.size(); ++i) {
    if (!std::isfinite(data[i])) {
      return Error{path + ": NaN or infinite value at pose " + std::to_string(i / kPoseFloats)};
    }
  }
  return std::move(poses.value().data);
}

Result<std::vector<std::int64_t>> read_exemplars_npy(const std::string& path,
                                                     std::int64_t frame_count) {
  Result<NpyArray<std::int64_t>> ex = read_npy_i64(path);
  if (!ex) return ex.error();
  if (ex.value().shape.size() != 1) return Error{path + ": exemplars must be a 1-D array"};
  const std::vector<std::int64_t>& v = ex.value().data;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < 0 || v[i] >= frame_count) {
      return Error{path + ": exemplar " + std::to_string(i) + " is frame " + std::to_string(v[i]) +
                   ", outside the " + std::to_string(frame_count) + " poses"};
    }
    if (i > 0 && v[i] <= v[i - 1]) {
      return Error{path + ": exemplars must be sorted and distinct (entry " + std::to_string(i) +
                   ")"};
    }
  }
  return std::move(ex.value().data);
}

Result<PoseSet> read_pose_set(const std::string& poses_path, const std::string& clips_path) {
  Result<std::vector<float>> poses = read_poses_npy(poses_path);
  if (!poses) return poses.error();
  const auto frames = static_cast<std::int64_t>(poses.value().size() / kPoseFloats);
  Result<std::vector<ClipRecord>> clips = read_clips_csv(clips_path);
  if (!clips) return clips.error();
  std::int64_t next = 0;
  for (std::size_t i = 0; i < clips.value().size(); ++i) {
    const ClipRecord& c = clips.value()[i];
    if (c.first_frame != next || c.frame_count <= 0) {
      return Error{where(clips_path, static_cast<int>(i) + 2) + "clip '" + c.name +
                   "' does not start where the previous clip ends (frame " + std::to_string(next) +
                   ") or is empty"};
    }
    next += c.frame_count;
  }
  if (next != frames) {
    return Error{clips_path + ": clips cover " + std::to_string(next) + " frames, " + poses_path +
                 " holds " + std::to_string(frames)};
  }
  PoseSet set;
  set.poses = std::move(poses.value());
  set.clips = std::move(clips.value());
  return set;
}

}  // namespace posetree
