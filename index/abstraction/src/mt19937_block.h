// MT19937 that makes its 624 words a block at a time, as std::mt19937(seed) draws them one by one.
#pragma once

#include <array>
#include <cstdint>

namespace posetree {

// The Mersenne Twister word stream of std::mt19937(seed) (numpy's RandomState(seed)), by blocks.
class Mt19937Block {
 public:
  static constexpr int kWords = 624;

  explicit Mt19937Block(std::uint32_t seed);

  // The next kWords tempered words, valid until the next call.
  const std::uint32_t* next_block();

 private:
  void twist();  // the whole state at once: loops the compiler can vectorise, unlike word by word

  std::array<std::uint32_t, kWords> state_;
  std::array<std::uint32_t, kWords> words_;
};

}  // namespace posetree
