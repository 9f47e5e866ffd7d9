#include "posetree/encoder/backward.h"

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {
namespace {

// Adds the row sums of `m` to a bias gradient in the caller's buffer. Summed into an aligned
// vector first: assigned straight into that buffer, Eigen would sum the rows its alignment peels
// off one at a time and the rest a packet of rows at a time, in another order, so the bits
// would depend on where the buffer lies (README, "Instruction sets").
template <class S, class M>
void add_row_sums(const M& m, Eigen::Map<Mat<S>> bias_grad, Vec<S>& sums) {
  sums.noalias() = m.rowwise().sum();
  bias_grad.col(0) += sums;
}

// BPTT through one LSTM direction; d_h holds dLoss/dh_t from above for every column.
template <class S>
void lstm_backward(const EncoderModel<S>& model, BlockId wx_id, const Mat<S>& x,
                   const BatchShape& s, const LstmTape<S>& tape, const Mat<S>& d_h, S* grad,
                   BackwardScratch<S>& w) {
  const int H = model.config.hidden;
  const int B = s.batch;
  const int T = s.steps;
  const auto wh = block_view(model.layout, model.params, static_cast<BlockId>(wx_id + 1));
  w.d_gates.resize(4 * H, x.cols());
  w.dc.setZero(H, B);
  w.dh_next.setZero(H, B);
  for (int t = T - 1; t >= 0; --t) {
    const auto g = tape.gates.middleCols(t * B, B).array();
    const auto i = g.topRows(H);
    const auto f = g.middleRows(H, H);
    const auto gg = g.middleRows(2 * H, H);
    const auto o = g.bottomRows(H);
    const auto tc = tape.cells.middleCols(t * B, B).array().tanh().eval();
    w.dh = d_h.middleCols(t * B, B) + w.dh_next;
    const auto dh = w.dh.array();
    w.dc.array() += dh * o * (S(1) - tc.square());
    auto dp = w.d_gates.middleCols(t * B, B).array();
    dp.bottomRows(H) = dh * tc * o * (S(1) - o);
    dp.topRows(H) = w.dc.array() * gg * i * (S(1) - i);
    dp.middleRows(2 * H, H) = w.dc.array() * i * (S(1) - gg.square());
    if (t > 0) {
      dp.middleRows(H, H) =
          w.dc.array() * tape.cells.middleCols((t - 1) * B, B).array() * f * (S(1) - f);
    } else {
      dp.middleRows(H, H).setZero();
    }
    w.dc.array() *= f;
    if (t > 0) w.dh_next.noalias() = wh.transpose() * w.d_gates.middleCols(t * B, B);
  }
  // The weight gradients of all steps at once: three large GEMMs instead of 3T small ones.
  block_view(model.layout, grad, wx_id).noalias() += w.d_gates * x.transpose();
  if (T > 1) {
    block_view(model.layout, grad, static_cast<BlockId>(wx_id + 1)).noalias() +=
        w.d_gates.rightCols((T - 1) * B) * tape.hidden.leftCols((T - 1) * B).transpose();
  }
  add_row_sums<S>(w.d_gates, block_view(model.layout, grad, static_cast<BlockId>(wx_id + 2)),
                  w.row_sums);
}

// Back through the decoder; leaves dLoss/dz of the decoded columns in w.d_z.
template <class S>
double decoder_backward(const EncoderModel<S>& model, const ForwardTape<S>& tape,
                        const LossTargets<S>& targets, S* grad, BackwardScratch<S>& w) {
  const int C = model.config.code_dim;
  const int W = model.config.decoder_width;
  const ParamLayout& L = model.layout;
  w.d_out = tape.out - targets.windows;
  const double sum = static_cast<double>(w.d_out.squaredNorm());
  w.d_out *= static_cast<S>(2.0 / targets.window_values);
  block_view(L, grad, kOutW).noalias() += w.d_out * tape.cat3.transpose();
  add_row_sums<S>(w.d_out, block_view(L, grad, kOutB), w.row_sums);
  w.d_cat3.noalias() = block_view(L, model.params, kOutW).transpose() * w.d_out;
  // ReLU passes gradient where its output is positive.
  w.d_cat3.topRows(W) = (tape.cat3.topRows(W).array() > S(0)).select(w.d_cat3.topRows(W), S(0));
  block_view(L, grad, kDec2W).noalias() += w.d_cat3.topRows(W) * tape.cat2.transpose();
  add_row_sums<S>(w.d_cat3.topRows(W), block_view(L, grad, kDec2B), w.row_sums);
  w.d_cat2.noalias() = block_view(L, model.params, kDec2W).transpose() * w.d_cat3.topRows(W);
  w.d_p1 = (tape.cat2.topRows(W).array() > S(0)).select(w.d_cat2.topRows(W), S(0));
  block_view(L, grad, kDec1W).noalias() += w.d_p1 * tape.cat1.transpose();
  add_row_sums<S>(w.d_p1, block_view(L, grad, kDec1B), w.row_sums);
  Mat<S> d_zsel = w.d_cat3.bottomRows(C) + w.d_cat2.bottomRows(C);
  d_zsel.noalias() += block_view(L, model.params, kDec1W).transpose() * w.d_p1;
  w.d_z.setZero(C, tape.z.cols());
  for (std::size_t m = 0; m < tape.decode_cols.size(); ++m) {
    w.d_z.col(tape.decode_cols[m]) += d_zsel.col(m);
  }
  return sum / targets.window_values;
}

}  // namespace

template <class S>
LossValue accumulate_gradient(const EncoderModel<S>& model, const ForwardTape<S>& tape,
                              const LossTargets<S>& targets, S* grad, BackwardScratch<S>& w) {
  const int H = model.config.hidden;
  const BatchShape& s = tape.shape;
  LossValue loss;
  loss.reconstruction = decoder_backward(model, tape, targets, grad, w);
  const S pair_scale = static_cast<S>(2.0 * targets.beta / targets.pair_count);
  double smooth = 0;
  for (const auto& [prev, cur] : targets.pairs) {
    const Vec<S> diff = tape.z.col(cur) - tape.z.col(prev);
    smooth += static_cast<double>(diff.squaredNorm());
    w.d_z.col(cur) += pair_scale * diff;
    w.d_z.col(prev) -= pair_scale * diff;
  }
  loss.smoothness = smooth / targets.pair_count;
  // z = tanh(p): dp = dz * (1 - z^2).
  w.d_z.array() *= S(1) - tape.z.array().square();
  block_view(model.layout, grad, kCodeW).noalias() += w.d_z * tape.hcat.transpose();
  add_row_sums<S>(w.d_z, block_view(model.layout, grad, kCodeB), w.row_sums);
  w.d_hcat.noalias() = block_view(model.layout, model.params, kCodeW).transpose() * w.d_z;
  w.d_h_fwd = w.d_hcat.topRows(H);
  w.d_h_bwd.setZero(H, tape.z.cols());
  for (int b = 0; b < s.batch; ++b) {
    const int L = s.lengths[b];
    for (int t = 0; t < L; ++t) {
      w.d_h_bwd.col(s.col(L - 1 - t, b)) = w.d_hcat.col(s.col(t, b)).bottomRows(H);
    }
  }
  // Padded steps come after each sequence's end in both runs, so their gradients stay zero.
  lstm_backward(model, kFwdWx, tape.x, s, tape.fwd, w.d_h_fwd, grad, w);
  lstm_backward(model, kBwdWx, tape.x_rev, s, tape.bwd, w.d_h_bwd, grad, w);
  return loss;
}

template LossValue accumulate_gradient<float>(const EncoderModel<float>&, const ForwardTape<float>&,
                                              const LossTargets<float>&, float*,
                                              BackwardScratch<float>&);
template LossValue accumulate_gradient<double>(const EncoderModel<double>&,
                                               const ForwardTape<double>&,
                                               const LossTargets<double>&, double*,
                                               BackwardScratch<double>&);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
