// Adam (Kingma & Ba) over a flat parameter vector, with bias correction.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree::encoder {

struct AdamState {
  std::vector<float> m;  // first-moment estimates
  std::vector<float> v;  // second-moment estimates
  std::int64_t step = 0;
};

struct AdamOptions {
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;
};

// Zero moments for `count` parameters.
AdamState make_adam_state(std::size_t count);

// One update of `params` by `grad` at learning rate `lr`.
void adam_step(std::vector<float>& params, const std::vector<float>& grad, double lr,
               AdamState& state, const AdamOptions& options = {});

}  // namespace posetree::encoder
