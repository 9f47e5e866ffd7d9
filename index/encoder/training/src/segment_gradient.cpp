#include "posetree/encoder/segment_gradient.h"

#include <algorithm>

namespace posetree::encoder {
inline namespace POSETREE_ENCODER_ISA {

template <class S>
LossValue segment_gradient(const EncoderModel<S>& model, const float* poses, const ClipSpan* clips,
                           const Segment* segs, int count, const StepCounts& counts, double beta,
                           S* grad, StepWorkspace<S>& ws) {
  const int D = model.config.input_dim;
  const int K = model.config.context;
  std::vector<const float*> seqs;
  std::vector<int> lengths;
  for (int k = 0; k < count; ++k) {
    seqs.push_back(poses + segs[k].input_begin * D);
    lengths.push_back(segs[k].length());
  }
  load_batch(model, seqs, lengths, ws.tape);
  run_encoder(model, ws.tape);
  ws.decode_cols.clear();
  ws.targets.pairs.clear();
  for (int k = 0; k < count; ++k) {
    for (std::int64_t f = segs[k].code_begin; f < segs[k].code_end; ++f) {
      const int col = ws.tape.shape.col(static_cast<int>(f - segs[k].input_begin), k);
      if (f > segs[k].code_begin) ws.targets.pairs.emplace_back(ws.decode_cols.back(), col);
      ws.decode_cols.push_back(col);
    }
  }
  run_decoder(model, ws.decode_cols, ws.tape);
  Mat<S>& y = ws.targets.windows;
  y.resize(model.config.output_dim(), static_cast<int>(ws.decode_cols.size()));
  const S inv_scale = S(1) / model.input_scale;
  int m = 0;
  for (int k = 0; k < count; ++k) {
    const ClipSpan& clip = clips[segs[k].clip];
    for (std::int64_t f = segs[k].code_begin; f < segs[k].code_end; ++f, ++m) {
      for (int j = -K; j <= K; ++j) {
        const std::int64_t src = std::clamp(f + j, clip.first, clip.first + clip.count - 1);
        for (int d = 0; d < D; ++d) {
          y((j + K) * D + d, m) =
              (static_cast<S>(poses[src * D + d]) - model.input_mean[d]) * inv_scale;
        }
      }
    }
  }
  ws.targets.window_values = counts.window_values;
  ws.targets.pair_count = counts.pair_count;
  ws.targets.beta = beta;
  return accumulate_gradient(model, ws.tape, ws.targets, grad, ws.scratch);
}

template LossValue segment_gradient<float>(const EncoderModel<float>&, const float*,
                                           const ClipSpan*, const Segment*, int, const StepCounts&,
                                           double, float*, StepWorkspace<float>&);
template LossValue segment_gradient<double>(const EncoderModel<double>&, const float*,
                                            const ClipSpan*, const Segment*, int, const StepCounts&,
                                            double, double*, StepWorkspace<double>&);

}  // namespace POSETREE_ENCODER_ISA
}  // namespace posetree::encoder
