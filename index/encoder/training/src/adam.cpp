#include "posetree/encoder/adam.h"

#include <cassert>
#include <cmath>

namespace posetree::encoder {

AdamState make_adam_state(std::size_t count) {
  AdamState s;
  s.m.assign(count, 0.0f);
  s.v.assign(count, 0.0f);
  return s;
}

void adam_step(std::vector<float>& params, const std::vector<float>& grad, double lr,
               AdamState& state, const AdamOptions& o) {
  assert(params.size() == grad.size() && state.m.size() == grad.size());
  state.step += 1;
  const double c1 = 1 - std::pow(o.beta1, static_cast<double>(state.step));
  const double c2 = 1 - std::pow(o.beta2, static_cast<double>(state.step));
  // The bias corrections fold into one step size (Kingma & Ba, end of section 2).
  const float step = static_cast<float>(lr * std::sqrt(c2) / c1);
  const float eps = static_cast<float>(o.epsilon * std::sqrt(c2));
  const float b1 = static_cast<float>(o.beta1);
  const float b2 = static_cast<float>(o.beta2);
  for (std::size_t k = 0; k < params.size(); ++k) {
    const float g = grad[k];
    state.m[k] = b1 * state.m[k] + (1 - b1) * g;
    state.v[k] = b2 * state.v[k] + (1 - b2) * g * g;
    params[k] -= step * state.m[k] / (std::sqrt(state.v[k]) + eps);
  }
}

}  // namespace posetree::encoder
