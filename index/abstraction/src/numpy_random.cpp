#include "posetree/abstraction/numpy_random.h"

#include <cmath>

namespace posetree {

double LegacyNormal::next_double() {
  const auto a = static_cast<std::uint32_t>(engine_());
  return legacy_double(a, static_cast<std::uint32_t>(engine_()));
}

double LegacyNormal::next() {
  if (has_saved_) {
    has_saved_ = false;
    return saved_;
  }
  double x1 = 0, x2 = 0, r2 = 0;
  do {
    x1 = 2.0 * next_double() - 1.0;
    x2 = 2.0 * next_double() - 1.0;
    r2 = x1 * x1 + x2 * x2;
  } while (r2 >= 1.0 || r2 == 0.0);
  // Same expression and order as numpy's legacy_gauss, so glibc gives the same bits.
  const double f = std::sqrt(-2.0 * std::log(r2) / r2);
  saved_ = f * x1;
  has_saved_ = true;
  return f * x2;
}

}  // namespace posetree
