#include "posetree/encoder/step_gradient.h"

#include <algorithm>
#include <cassert>

namespace posetree::encoder {

StepCounts count_step(const Segment* segs, int count, int output_dim) {
  StepCounts c;
  for (int k = 0; k < count; ++k) {
    const double coded = static_cast<double>(segs[k].code_end - segs[k].code_begin);
    c.window_values += coded * output_dim;
    c.pair_count += coded - 1;
  }
  c.pair_count = std::max(c.pair_count, 1.0);
  return c;
}

const TrainKernels& train_kernels(Isa isa) {
  assert(isa_available(isa));
#if defined(POSETREE_ENCODER_HAVE_AVX2)
  if (isa == Isa::kAvx2) return *posetree_encoder_kernels_avx2_train();
#endif
#if defined(POSETREE_ENCODER_HAVE_AVX512)
  if (isa == Isa::kAvx512) return *posetree_encoder_kernels_avx512_train();
#endif
  (void)isa;
  return *posetree_encoder_kernels_baseline_train();
}

void* GradientWorkspace::state() {
  const TrainKernels& k = train_kernels(isa_);
  return state_.get(k.create, k.destroy);
}

LossValue step_gradient(const EncoderModel<float>& model, const float* poses,
                        const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                        const StepCounts& counts, double beta, std::vector<float>& grad,
                        GradientWorkspace& workspace) {
  assert(grad.size() == model.params.size());
  return train_kernels(workspace.isa())
      .gradient_float(workspace.state(), model, poses, clips.data(), segs, count, counts, beta,
                      grad.data());
}

LossValue step_gradient(const EncoderModel<double>& model, const float* poses,
                        const std::vector<ClipSpan>& clips, const Segment* segs, int count,
                        const StepCounts& counts, double beta, std::vector<double>& grad,
                        GradientWorkspace& workspace) {
  assert(grad.size() == model.params.size());
  return train_kernels(workspace.isa())
      .gradient_double(workspace.state(), model, poses, clips.data(), segs, count, counts, beta,
                       grad.data());
}

}  // namespace posetree::encoder
