#include "mt19937_block.h"

namespace posetree {

namespace {

constexpr int kShift = 397;  // MT19937's middle word offset

std::uint32_t twisted(std::uint32_t upper, std::uint32_t lower, std::uint32_t middle) {
  const std::uint32_t y = (upper & 0x80000000u) | (lower & 0x7fffffffu);
  return middle ^ (y >> 1) ^ ((0u - (y & 1u)) & 0x9908b0dfu);
}

}  // namespace

Mt19937Block::Mt19937Block(std::uint32_t seed) {
  state_[0] = seed;
  for (int i = 1; i < kWords; ++i) {
    state_[i] =
        1812433253u * (state_[i - 1] ^ (state_[i - 1] >> 30)) + static_cast<std::uint32_t>(i);
  }
}

void Mt19937Block::twist() {
  constexpr int kSplit = kWords - kShift;  // from here on the middle word is already new
  for (int i = 0; i < kSplit; ++i)
    state_[i] = twisted(state_[i], state_[i + 1], state_[i + kShift]);
  for (int i = kSplit; i < kWords - 1; ++i) {
    state_[i] = twisted(state_[i], state_[i + 1], state_[i - kSplit]);
  }
  state_[kWords - 1] = twisted(state_[kWords - 1], state_[0], state_[kShift - 1]);
}

const std::uint32_t* Mt19937Block::next_block() {
  twist();
  for (int i = 0; i < kWords; ++i) {
    std::uint32_t y = state_[i];
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c5680u;
    y ^= (y << 15) & 0xefc60000u;
    y ^= y >> 18;
    words_[i] = y;
  }
  return words_.data();
}

}  // namespace posetree
