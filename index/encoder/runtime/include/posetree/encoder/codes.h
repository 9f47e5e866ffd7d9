// Inference: the 128-d code of every frame, and of a stretch of poses a client sends.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/encoder/isa.h"
#include "posetree/encoder/kernels.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

// One thread's buffers for the inference kernels of one instruction set, created and freed by
// that build's own code on first use; reuse it so steady state does not allocate.
class EncodeWorkspace {
 public:
  // An `isa` this CPU cannot run falls back to the baseline.
  EncodeWorkspace() : EncodeWorkspace(selected_isa()) {}
  explicit EncodeWorkspace(Isa isa) : isa_(isa_available(isa) ? isa : Isa::kBaseline) {}
  Isa isa() const { return isa_; }
  void* state();  // the build's own workspace, made on first use

 private:
  Isa isa_;
  BuildState state_;
};

// Codes (frames x code_dim, row-major) for every frame of every clip. Each clip is cut into runs
// as in training, so a frame's code never depends on another clip. pose_dim must match the model.
// `progress` (when set) hears frames coded so far and the total, from one thread at a time.
Result<std::vector<float>> encode_frames(
    const EncoderModel<float>& model, const float* poses, std::int64_t frames, int pose_dim,
    const std::vector<ClipSpan>& clips, int threads = 2,
    const std::function<void(std::int64_t done, std::int64_t total)>& progress = {},
    Isa isa = selected_isa());

// Codes for each of `frames` poses of one stretch (e.g. a 61-frame window; its centre frame's code
// is the window's), cut like a clip; `codes` holds frames x code_dim. Reuses `workspace`.
Status encode_stretch(const EncoderModel<float>& model, const float* poses, int frames,
                      float* codes, EncodeWorkspace& workspace);

// The segment of a stretch of `frames` poses (cut like a clip) that codes frame `frame`: only
// its poses [input_begin, input_end) decide that frame's code.
Result<Segment> stretch_segment(const EncoderModel<float>& model, int frames, int frame);

// Frame `frame`'s code from `segment` alone (poses outside it are not read), equal to
// encode_stretch's row for that frame when `segment` comes from stretch_segment.
Status encode_segment_frame(const EncoderModel<float>& model, const float* poses,
                            const Segment& segment, std::int64_t frame, float* code,
                            EncodeWorkspace& workspace);

}  // namespace posetree::encoder
