// The training loss (reconstruction MSE + beta * mean ||z_t - z_{t-1}||^2) and its gradient by
// backpropagation through time.
#pragma once

#include <utility>
#include <vector>

#include "posetree/encoder/forward.h"
#include "posetree/encoder/step_gradient.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {

// What the loss compares against for one forward tape.
template <class S>
struct LossTargets {
  Mat<S> windows;                          // O x M: the true windows of tape.decode_cols
  std::vector<std::pair<int, int>> pairs;  // tape columns (t-1, t) for the smoothness term
  // Normalizers for the whole step, so several threads' partial sums add up to the mean.
  double window_values = 1;  // number of reconstructed values (M x O over all threads)
  double pair_count = 1;     // number of pairs over all threads
  double beta = 0;
};

// Reusable gradient buffers of one thread.
template <class S>
struct BackwardScratch {
  Mat<S> d_out, d_cat3, d_cat2, d_p1, d_z, d_hcat, d_h_fwd, d_h_bwd, d_gates;
  Mat<S> dh, dc, dh_next;
  Vec<S> row_sums;  // a bias gradient before it is added to the caller's buffer
};

// Adds the gradient of the loss over `tape` (after run_encoder and run_decoder) to `grad`
// (model.params.size() values, same layout) and returns the loss.
template <class S>
LossValue accumulate_gradient(const EncoderModel<S>& model, const ForwardTape<S>& tape,
                              const LossTargets<S>& targets, S* grad, BackwardScratch<S>& scratch);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
