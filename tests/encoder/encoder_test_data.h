// Small seeded models and motions for the encoder tests.
#pragma once

#include <cmath>
#include <vector>

#include "posetree/encoder/model.h"
#include "posetree/encoder/seeded_random.h"
#include "posetree/encoder/segments.h"

namespace posetree::test {

// A model small enough for finite differences: every block a handful of numbers.
inline encoder::EncoderConfig tiny_config() {
  encoder::EncoderConfig c;
  c.input_dim = 3;
  c.hidden = 4;
  c.code_dim = 3;
  c.decoder_width = 5;
  c.context = 2;
  c.segment = 4;
  return c;
}

// Seeded weights with every bias and the normalization moved off their defaults too.
template <class S>
encoder::EncoderModel<S> jittered_model(const encoder::EncoderConfig& c, std::uint64_t seed) {
  encoder::EncoderModel<S> m = encoder::init_model<S>(c, seed);
  encoder::SeededRandom rng(seed + 7);
  for (S& p : m.params) p += static_cast<S>(0.3 * (rng.uniform() - 0.5));
  for (S& v : m.input_mean) v = static_cast<S>(rng.uniform() - 0.5);
  m.input_scale = S(0.8);
  return m;
}

// Seeded smooth motion: each feature a sine of its own phase and speed, plus a little noise.
inline std::vector<float> synthetic_motion(std::int64_t frames, int dim, std::uint64_t seed) {
  encoder::SeededRandom rng(seed);
  std::vector<double> phase(dim), speed(dim), amp(dim);
  for (int d = 0; d < dim; ++d) {
    phase[d] = 6.28 * rng.uniform();
    speed[d] = 0.05 + 0.15 * rng.uniform();
    amp[d] = 0.5 + rng.uniform();
  }
  std::vector<float> poses(frames * dim);
  for (std::int64_t f = 0; f < frames; ++f) {
    for (int d = 0; d < dim; ++d) {
      poses[f * dim + d] = static_cast<float>(amp[d] * std::sin(speed[d] * f + phase[d]) +
                                              0.01 * (rng.uniform() - 0.5));
    }
  }
  return poses;
}

}  // namespace posetree::test
