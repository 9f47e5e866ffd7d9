// One thread's share of a training step: forward, loss and gradient over some segments (the
// kernel layer; callers use step_gradient.h, which picks the instruction set).
#pragma once

#include <vector>

#include "posetree/encoder/backward.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {

// Buffers one thread reuses from step to step.
template <class S>
struct StepWorkspace {
  ForwardTape<S> tape;
  LossTargets<S> targets;
  BackwardScratch<S> scratch;
  std::vector<int> decode_cols;
};

// Adds the gradient over segs[0..count) to `grad` and returns their share of the loss. Windows
// are cut from `poses` (input_dim floats a frame) around each coded frame, repeating the clip's
// end frames where the window runs past them.
// `clips` is indexed by Segment::clip; `grad` holds model.params.size() values.
template <class S>
LossValue segment_gradient(const EncoderModel<S>& model, const float* poses, const ClipSpan* clips,
                           const Segment* segs, int count, const StepCounts& counts, double beta,
                           S* grad, StepWorkspace<S>& ws);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
