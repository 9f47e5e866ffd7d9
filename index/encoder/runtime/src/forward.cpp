#include "posetree/encoder/forward.h"

#include <algorithm>
#include <cassert>

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {
namespace {

// Takes the block by value: it is a view, so assigning writes through.
template <class S, class Block>
void sigmoid_in_place(Block m) {
  // sigma(x) = (tanh(x/2) + 1) / 2 uses Eigen's vectorized tanh and never overflows.
  m = ((m.array() * S(0.5)).tanh() + S(1)) * S(0.5);
}

// One direction over the whole batch: a GEMM for the inputs, then one GEMM per step for the
// first `steps` steps.
template <class S>
void run_lstm(const EncoderModel<S>& model, BlockId wx_id, const Mat<S>& x, const BatchShape& s,
              int steps, LstmTape<S>& tape) {
  const int H = model.config.hidden;
  const int B = s.batch;
  const auto wx = block_view(model.layout, model.params, wx_id);
  const auto wh = block_view(model.layout, model.params, static_cast<BlockId>(wx_id + 1));
  const auto bias = block_view(model.layout, model.params, static_cast<BlockId>(wx_id + 2));
  tape.gates.resize(4 * H, x.cols());
  tape.cells.resize(H, x.cols());
  tape.hidden.resize(H, x.cols());
  tape.gates.noalias() = wx * x;
  tape.gates.colwise() += bias.col(0);
  for (int t = 0; t < steps; ++t) {
    auto g = tape.gates.middleCols(t * B, B);
    if (t > 0) g.noalias() += wh * tape.hidden.middleCols((t - 1) * B, B);
    sigmoid_in_place<S>(g.topRows(2 * H));
    g.middleRows(2 * H, H) = g.middleRows(2 * H, H).array().tanh();
    sigmoid_in_place<S>(g.bottomRows(H));
    auto c = tape.cells.middleCols(t * B, B);
    c = g.topRows(H).cwiseProduct(g.middleRows(2 * H, H));
    if (t > 0) c += g.middleRows(H, H).cwiseProduct(tape.cells.middleCols((t - 1) * B, B));
    tape.hidden.middleCols(t * B, B) = g.bottomRows(H).cwiseProduct(c.array().tanh().matrix());
  }
}

}  // namespace

template <class S>
void load_batch(const EncoderModel<S>& model, const std::vector<const float*>& sequences,
                const std::vector<int>& lengths, ForwardTape<S>& tape) {
  assert(sequences.size() == lengths.size() && !lengths.empty());
  const int D = model.config.input_dim;
  BatchShape& s = tape.shape;
  s.batch = static_cast<int>(lengths.size());
  s.steps = *std::max_element(lengths.begin(), lengths.end());
  s.lengths = lengths;
  tape.x.setZero(D, s.steps * s.batch);
  tape.x_rev.setZero(D, s.steps * s.batch);
  const S inv_scale = S(1) / model.input_scale;
  for (int b = 0; b < s.batch; ++b) {
    const int L = lengths[b];
    for (int t = 0; t < L; ++t) {
      const float* pose = sequences[b] + static_cast<std::size_t>(t) * D;
      for (int d = 0; d < D; ++d) {
        const S v = (static_cast<S>(pose[d]) - model.input_mean[d]) * inv_scale;
        tape.x(d, s.col(t, b)) = v;
        tape.x_rev(d, s.col(L - 1 - t, b)) = v;
      }
    }
  }
}

template <class S>
void run_encoder(const EncoderModel<S>& model, ForwardTape<S>& tape) {
  const int H = model.config.hidden;
  const BatchShape& s = tape.shape;
  run_lstm(model, kFwdWx, tape.x, s, s.steps, tape.fwd);
  run_lstm(model, kBwdWx, tape.x_rev, s, s.steps, tape.bwd);
  tape.hcat.setZero(2 * H, tape.x.cols());
  for (int b = 0; b < s.batch; ++b) {
    const int L = s.lengths[b];
    for (int t = 0; t < L; ++t) {
      tape.hcat.col(s.col(t, b)).topRows(H) = tape.fwd.hidden.col(s.col(t, b));
      tape.hcat.col(s.col(t, b)).bottomRows(H) = tape.bwd.hidden.col(s.col(L - 1 - t, b));
    }
  }
  const auto w = block_view(model.layout, model.params, kCodeW);
  const auto bias = block_view(model.layout, model.params, kCodeB);
  tape.z.resize(model.config.code_dim, tape.x.cols());
  tape.z.noalias() = w * tape.hcat;
  tape.z.colwise() += bias.col(0);
  tape.z = tape.z.array().tanh();
}

template <class S>
void run_encoder_step(const EncoderModel<S>& model, int t, ForwardTape<S>& tape, S* code) {
  const int H = model.config.hidden;
  const BatchShape& s = tape.shape;
  assert(s.batch == 1 && t >= 0 && t < s.steps);
  const int L = s.steps;
  // The forward LSTM reaches t after t + 1 steps, the backward one after L - t.
  run_lstm(model, kFwdWx, tape.x, s, t + 1, tape.fwd);
  run_lstm(model, kBwdWx, tape.x_rev, s, L - t, tape.bwd);
  // The code layer as the whole run does it, over every column (the others zero): a GEMM's
  // column does not depend on the other columns, so the code is bit for bit the whole run's,
  // which a matrix-vector product (another order of sums under FMA) would not be.
  tape.hcat.setZero(2 * H, L);
  tape.hcat.col(t).topRows(H) = tape.fwd.hidden.col(t);
  tape.hcat.col(t).bottomRows(H) = tape.bwd.hidden.col(L - 1 - t);
  tape.z.resize(model.config.code_dim, L);
  tape.z.noalias() = block_view(model.layout, model.params, kCodeW) * tape.hcat;
  Eigen::Map<Vec<S>> z(code, model.config.code_dim);
  z = (tape.z.col(t) + block_view(model.layout, model.params, kCodeB).col(0)).array().tanh();
}

template <class S>
void run_decoder(const EncoderModel<S>& model, const std::vector<int>& cols, ForwardTape<S>& tape) {
  const int C = model.config.code_dim;
  const int W = model.config.decoder_width;
  const int M = static_cast<int>(cols.size());
  const ParamLayout& L = model.layout;
  tape.decode_cols = cols;
  tape.cat1.resize(C, M);
  for (int m = 0; m < M; ++m) tape.cat1.col(m) = tape.z.col(cols[m]);
  tape.cat2.resize(W + C, M);
  tape.cat3.resize(W + C, M);
  tape.cat2.bottomRows(C) = tape.cat1;
  tape.cat3.bottomRows(C) = tape.cat1;
  // Copy and concatenate: every layer sees z itself (seed Fig. 11).
  tape.cat2.topRows(W).noalias() = block_view(L, model.params, kDec1W) * tape.cat1;
  tape.cat2.topRows(W).colwise() += block_view(L, model.params, kDec1B).col(0);
  tape.cat2.topRows(W) = tape.cat2.topRows(W).cwiseMax(S(0));
  tape.cat3.topRows(W).noalias() = block_view(L, model.params, kDec2W) * tape.cat2;
  tape.cat3.topRows(W).colwise() += block_view(L, model.params, kDec2B).col(0);
  tape.cat3.topRows(W) = tape.cat3.topRows(W).cwiseMax(S(0));
  tape.out.resize(model.config.output_dim(), M);
  tape.out.noalias() = block_view(L, model.params, kOutW) * tape.cat3;
  tape.out.colwise() += block_view(L, model.params, kOutB).col(0);
}

template void load_batch<float>(const EncoderModel<float>&, const std::vector<const float*>&,
                                const std::vector<int>&, ForwardTape<float>&);
template void load_batch<double>(const EncoderModel<double>&, const std::vector<const float*>&,
                                 const std::vector<int>&, ForwardTape<double>&);
template void run_encoder<float>(const EncoderModel<float>&, ForwardTape<float>&);
template void run_encoder<double>(const EncoderModel<double>&, ForwardTape<double>&);
template void run_encoder_step<float>(const EncoderModel<float>&, int, ForwardTape<float>&, float*);
template void run_decoder<float>(const EncoderModel<float>&, const std::vector<int>&,
                                 ForwardTape<float>&);
template void run_decoder<double>(const EncoderModel<double>&, const std::vector<int>&,
                                  ForwardTape<double>&);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
