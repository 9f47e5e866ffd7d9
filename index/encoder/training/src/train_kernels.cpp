// The training kernel table of one instruction-set build (compiled once per build, see
// index/encoder/CMakeLists.txt).
#include "posetree/encoder/segment_gradient.h"
#include "posetree/encoder/step_gradient.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {
namespace {

// Both precisions' buffers; a thread uses one of them.
struct TrainState {
  StepWorkspace<float> single;
  StepWorkspace<double> twice;
};

void* create_state() {
  return new TrainState;
}

void destroy_state(void* state) {
  delete static_cast<TrainState*>(state);
}

LossValue gradient_float(void* state, const EncoderModel<float>& model, const float* poses,
                         const ClipSpan* clips, const Segment* segs, int count,
                         const StepCounts& counts, double beta, float* grad) {
  return segment_gradient(model, poses, clips, segs, count, counts, beta, grad,
                          static_cast<TrainState*>(state)->single);
}

LossValue gradient_double(void* state, const EncoderModel<double>& model, const float* poses,
                          const ClipSpan* clips, const Segment* segs, int count,
                          const StepCounts& counts, double beta, double* grad) {
  return segment_gradient(model, poses, clips, segs, count, counts, beta, grad,
                          static_cast<TrainState*>(state)->twice);
}

constexpr TrainKernels kTable = {create_state, destroy_state, gradient_float, gradient_double};

}  // namespace
}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder

extern "C" __attribute__((visibility("default"))) const posetree::encoder::TrainKernels*
POSETREE_ENCODER_ENTRY(train)() {
  return &posetree::encoder::kTable;
}
