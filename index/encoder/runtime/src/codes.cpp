#include "posetree/encoder/codes.h"

#include <cmath>
#include <mutex>
#include <string>
#include <thread>

namespace posetree::encoder {
namespace {

// How many runs share one forward pass; more only adds padding at this size.
constexpr int kRunsPerBatch = 16;

// Codes the segments [begin, end) of `segs`, writing each coded frame's row of `codes`; with
// `only_frame` >= 0, just that frame's code, into codes' first row.
void encode_segments(const EncoderModel<float>& model, const float* poses, const Segment* segs,
                     std::size_t begin, std::size_t end, float* codes, ForwardTape<float>& tape,
                     std::int64_t only_frame = -1) {
  const int D = model.config.input_dim;
  const int C = model.config.code_dim;
  std::vector<const float*> seqs;
  std::vector<int> lengths;
  for (std::size_t first = begin; first < end; first += kRunsPerBatch) {
    const std::size_t last = std::min(end, first + kRunsPerBatch);
    seqs.clear();
    lengths.clear();
    for (std::size_t k = first; k < last; ++k) {
      seqs.push_back(poses + segs[k].input_begin * D);
      lengths.push_back(segs[k].length());
    }
    load_batch(model, seqs, lengths, tape);
    run_encoder(model, tape);
    for (std::size_t k = first; k < last; ++k) {
      const Segment& s = segs[k];
      const int b = static_cast<int>(k - first);
      for (std::int64_t f = s.code_begin; f < s.code_end; ++f) {
        if (only_frame >= 0 && f != only_frame) continue;
        const int t = static_cast<int>(f - s.input_begin);
        float* row = only_frame >= 0 ? codes : codes + f * C;
        Eigen::Map<Eigen::VectorXf>(row, C) = tape.z.col(tape.shape.col(t, b));
      }
    }
  }
}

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
    const std::function<void(std::int64_t done, std::int64_t total)>& progress) {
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
      ForwardTape<float> tape;
      const std::size_t end = segs.size() * (w + 1) / n;
      // Four forward passes between reports, so the passes hold the same segments as in one go.
      const std::size_t chunk = progress ? 4 * kRunsPerBatch : end;
      for (std::size_t first = segs.size() * w / n; first < end; first += chunk) {
        const std::size_t last = std::min(end, first + chunk);
        encode_segments(model, poses, segs.data(), first, last, codes.data(), tape);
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
                      float* codes, ForwardTape<float>& tape) {
  if (frames < 1) return Error{"encoder: a stretch needs at least one frame"};
  Status finite =
      check_finite(poses, static_cast<std::int64_t>(frames) * model.config.input_dim, "stretch");
  if (!finite) return finite;
  const std::vector<Segment> segs =
      cut_segments({ClipSpan{0, frames}}, model.config.segment, model.config.context);
  encode_segments(model, poses, segs.data(), 0, segs.size(), codes, tape);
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
                            ForwardTape<float>& tape) {
  if (frame < segment.code_begin || frame >= segment.code_end)
    return Error{"encoder: frame " + std::to_string(frame) + " is not coded by the segment"};
  const std::int64_t D = model.config.input_dim;
  Status finite = check_finite(poses + segment.input_begin * D,
                               (segment.input_end - segment.input_begin) * D, "stretch");
  if (!finite) return finite;
  encode_segments(model, poses, &segment, 0, 1, code, tape, frame);
  return Ok{};
}

}  // namespace posetree::encoder
