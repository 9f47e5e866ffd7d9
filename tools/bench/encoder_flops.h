// The floating-point operations of the encoder's matrix products (2 m n k each), counted from
// the shapes in forward.cpp and backward.cpp; the element-wise work is left out.
#pragma once

#include "posetree/encoder/model.h"

// One forward + backward step over `batch` sequences of `steps` frames, `decoded` windows.
inline double step_flops(const posetree::encoder::EncoderConfig& c, int batch, int steps,
                         int decoded) {
  const double H = c.hidden, D = c.input_dim, C = c.code_dim, W = c.decoder_width;
  const double O = c.output_dim(), N = static_cast<double>(batch) * steps;
  const double R = static_cast<double>(batch) * (steps - 1);  // recurrent columns
  const double M = decoded;
  const double lstm_forward = 2 * 4 * H * D * N + 2 * 4 * H * H * R;
  const double decoder_forward = 2 * W * C * M + 2 * W * (W + C) * M + 2 * O * (W + C) * M;
  const double forward = 2 * lstm_forward + 2 * C * 2 * H * N + decoder_forward;
  // Backward: each decoder product twice (weights, inputs), the code layer twice, and per
  // direction dWx, dWh and the recurrent dh.
  const double backward = 2 * decoder_forward + 2 * (2 * C * 2 * H * N) +
                          2 * (2 * 4 * H * D * N + 2 * 2 * 4 * H * H * R);
  return forward + backward;
}

// The codes of one stretch of `frames` frames (one run): both LSTMs and the code layer.
inline double encode_flops(const posetree::encoder::EncoderConfig& c, int frames) {
  const double H = c.hidden, D = c.input_dim, C = c.code_dim, N = frames;
  return 2 * (2 * 4 * H * D * N + 2 * 4 * H * H * (N - 1)) + 2 * C * 2 * H * N;
}

// One frame's code from a stretch of `frames`: the input products over all frames, each LSTM's
// recurrence only as far as the centre, the code layer for one column.
inline double centre_flops(const posetree::encoder::EncoderConfig& c, int frames) {
  const double H = c.hidden, D = c.input_dim, C = c.code_dim, N = frames;
  const double steps = frames / 2;  // recurrent steps of each direction to reach the centre
  return 2 * (2 * 4 * H * D * N + 2 * 4 * H * H * steps) + 2 * C * 2 * H;
}
