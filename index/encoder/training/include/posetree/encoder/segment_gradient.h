// One thread's share of a training step: forward, loss and gradient over some segments.
#pragma once

#include <vector>

#include "posetree/encoder/backward.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

// Buffers one thread reuses from step to step.
template <class S>
struct StepWorkspace {
  ForwardTape<S> tape;
  LossTargets<S> targets;
  BackwardScratch<S> scratch;
  std::vector<int> decode_cols;
};

// The step's normalizers: reconstructed values and smoothness pairs over all its segments.
struct StepCounts {
  double window_values = 0;
  double pair_count = 0;
};
StepCounts count_step(const Segment* segs, int count, int output_dim);

// Adds the gradient over segs[0..count) to `grad` and returns their share of the loss. Windows
// are cut from `poses` (input_dim floats a frame) around each coded frame, repeating the clip's
// end frames where the window runs past them.
template <class S>
LossValue segment_gradient(const EncoderModel<S>& model, const float* poses,
                           const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                           const StepCounts& counts, double beta, std::vector<S>& grad,
                           StepWorkspace<S>& ws);

}  // namespace posetree::encoder
