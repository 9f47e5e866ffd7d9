// numpy's legacy RandomState normal draws, bit for bit, so our AP adds scikit-learn's exact noise.
#pragma once

#include <cstdint>
#include <random>

namespace posetree {

// numpy's legacy_double: a 53-bit double in [0, 1) from two MT19937 words.
inline double legacy_double(std::uint32_t a, std::uint32_t b) {
  return ((a >> 5) * 67108864.0 + (b >> 6)) / 9007199254740992.0;
}

// numpy.random.RandomState(seed).standard_normal(): MT19937 with the polar (Marsaglia) method.
class LegacyNormal {
 public:
  explicit LegacyNormal(std::uint32_t seed) : engine_(seed) {}

  // The next draw, as numpy's legacy_gauss returns it.
  double next();

 private:
  double next_double();  // numpy's 53-bit legacy_double in [0, 1)

  std::mt19937 engine_;
  double saved_ = 0;
  bool has_saved_ = false;
};

}  // namespace posetree
