// One thread's share of a training step on the instruction set of its workspace: the loss and
// gradient over some segments, through a table of plain functions per build (as kernels.h).
#pragma once

#include <vector>

#include "posetree/encoder/isa.h"
#include "posetree/encoder/kernels.h"
#include "posetree/encoder/model.h"
#include "posetree/encoder/segments.h"

namespace posetree::encoder {

// The two terms as sums divided by the step's normalizers.
struct LossValue {
  double reconstruction = 0;
  double smoothness = 0;
  double total(double beta) const { return reconstruction + beta * smoothness; }
};

// The step's normalizers: reconstructed values and smoothness pairs over all its segments.
struct StepCounts {
  double window_values = 0;
  double pair_count = 0;
};
StepCounts count_step(const Segment* segs, int count, int output_dim);

// The training kernels of one build; `grad` holds model.params.size() values and is added to.
struct TrainKernels {
  void* (*create)();       // a workspace (tapes, scratch) of this build, owned by this build
  void (*destroy)(void*);  // frees what create made
  LossValue (*gradient_float)(void* workspace, const EncoderModel<float>& model, const float* poses,
                              const ClipSpan* clips, const Segment* segs, int count,
                              const StepCounts& counts, double beta, float* grad);
  // The same in double, for the gradient check.
  LossValue (*gradient_double)(void* workspace, const EncoderModel<double>& model,
                               const float* poses, const ClipSpan* clips, const Segment* segs,
                               int count, const StepCounts& counts, double beta, double* grad);
};

// The table of `isa` (which must be available).
const TrainKernels& train_kernels(Isa isa);

// One thread's training buffers for one instruction set, reused from step to step.
class GradientWorkspace {
 public:
  // An `isa` this CPU cannot run falls back to the baseline.
  GradientWorkspace() : GradientWorkspace(selected_isa()) {}
  explicit GradientWorkspace(Isa isa) : isa_(isa_available(isa) ? isa : Isa::kBaseline) {}
  Isa isa() const { return isa_; }
  void* state();  // the build's own workspace, made on first use

 private:
  Isa isa_;
  BuildState state_;
};

// Adds the gradient over segs[0..count) to `grad` and returns their share of the loss. Windows
// are cut from `poses` (input_dim floats a frame) around each coded frame, repeating the clip's
// end frames where the window runs past them. Float trains; double is for the gradient check.
LossValue step_gradient(const EncoderModel<float>& model, const float* poses,
                        const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                        const StepCounts& counts, double beta, std::vector<float>& grad,
                        GradientWorkspace& workspace);
LossValue step_gradient(const EncoderModel<double>& model, const float* poses,
                        const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                        const StepCounts& counts, double beta, std::vector<double>& grad,
                        GradientWorkspace& workspace);

}  // namespace posetree::encoder

// Each build's entry point: the only global symbol its objects define (checked at build time).
extern "C" const posetree::encoder::TrainKernels* posetree_encoder_kernels_baseline_train();
extern "C" const posetree::encoder::TrainKernels* posetree_encoder_kernels_avx2_train();
extern "C" const posetree::encoder::TrainKernels* posetree_encoder_kernels_avx512_train();
