#include "posetree/encoder/codes.h"

#include <cmath>
#include <mutex>
#include <string>
#include <thread>

#include "posetree/encoder/kernels.h"

namespace posetree::encoder {
namespace {

// Four forward passes (of 16 runs) between progress reports, so the passes hold the same
// segments as in one go.
constexpr std::size_t kSegmentsPerReport = 64;

Status check_finite(const float* poses, std::int64_t count, const char* what) {
  for (std::int64_t k = 0; k < count; ++k) {
    if (!std::isfinite(poses[k])) {
      return Error{std::string(what) + ": value " + std::to_string(k) + " is NaN or infinite"};
    }
  }
  return Ok{};
}

}  // namespace

Result<std::vector<float>> encode_frames(
    const EncoderModel<float>& model, const float* poses, std::int64_t frames, int pose_dim,
    const std::vector<ClipSpan>& clips, int threads,
    const std::function<void(std::int64_t done, std::int64_t total)>& progress, Isa isa) {
  if (pose_dim != model.config.input_dim) {
    return Error{"encoder: poses have " + std::to_string(pose_dim) +
                 " floats per frame, the model " + std::to_string(model.config.input_dim)};
  }
  std::int64_t next = 0;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    if (clips[c].first != next || clips[c].count < 1) {
      return Error{"encoder: clip " + std::to_string(c) + " does not continue the previous one"};
    }
    next += clips[c].count;
  }
  if (next != frames) return Error{"encoder: the clips do not cover all frames"};
  Status finite = check_finite(poses, frames * pose_dim, "encoder poses");
  if (!finite) return finite.error();
  const std::vector<Segment> segs = cut_segments(clips, model.config.segment, model.config.context);
  std::vector<float> codes(static_cast<std::size_t>(frames) * model.config.code_dim);
  const int n = std::max(1, std::min<int>(threads, static_cast<int>(segs.size())));
  std::vector<std::thread> workers;
  std::mutex report;
  std::int64_t coded = 0;
  for (int w = 0; w < n; ++w) {
    workers.emplace_back([&, w]() {
      EncodeWorkspace workspace(isa);
      const std::size_t end = segs.size() * (w + 1) / n;
      const std::size_t chunk = progress ? kSegmentsPerReport : end;
      for (std::size_t first = segs.size() * w / n; first < end; first += chunk) {
        const std::size_t last = std::min(end, first + chunk);
        encode_kernels(isa).encode(workspace.state(), model, poses, segs.data() + first,
                                   last - first, codes.data(), -1);
        if (!progress) continue;
        std::int64_t frames_done = 0;
        for (std::size_t k = first; k < last; ++k)
          frames_done += segs[k].code_end - segs[k].code_begin;
        const std::lock_guard<std::mutex> lock(report);
        coded += frames_done;
        progress(coded, frames);
      }
    });
  }
  for (std::thread& t : workers) t.join();
  return codes;
}

Status encode_stretch(const EncoderModel<float>& model, const float* poses, int frames,
                      float* codes, EncodeWorkspace& workspace) {
  if (frames < 1) return Error{"encoder: a stretch needs at least one frame"};
  Status finite =
      check_finite(poses, static_cast<std::int64_t>(frames) * model.config.input_dim, "stretch");
  if (!finite) return finite;
  const std::vector<Segment> segs =
      cut_segments({ClipSpan{0, frames}}, model.config.segment, model.config.context);
  encode_kernels(workspace.isa())
      .encode(workspace.state(), model, poses, segs.data(), segs.size(), codes, -1);
  return Ok{};
}

Result<Segment> stretch_segment(const EncoderModel<float>& model, int frames, int frame) {
  if (frames < 1 || frame < 0 || frame >= frames)
    return Error{"encoder: frame " + std::to_string(frame) + " is not in a stretch of " +
                 std::to_string(frames) + " frames"};
  for (const Segment& s :
       cut_segments({ClipSpan{0, frames}}, model.config.segment, model.config.context)) {
    if (frame >= s.code_begin && frame < s.code_end) return s;
  }
  return Error{"encoder: no segment codes frame " + std::to_string(frame)};
}

Status encode_segment_frame(const EncoderModel<float>& model, const float* poses,
                            const Segment& segment, std::int64_t frame, float* code,
                            EncodeWorkspace& workspace) {
  if (frame < segment.code_begin || frame >= segment.code_end)
    return Error{"encoder: frame " + std::to_string(frame) + " is not coded by the segment"};
  const std::int64_t D = model.config.input_dim;
  Status finite = check_finite(poses + segment.input_begin * D,
                               (segment.input_end - segment.input_begin) * D, "stretch");
  if (!finite) return finite;
  encode_kernels(workspace.isa()).encode(workspace.state(), model, poses, &segment, 1, code, frame);
  return Ok{};
}

}  // namespace posetree::encoder
