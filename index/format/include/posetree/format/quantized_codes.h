// An 8-bit copy of the codes (section quantized_codes) that KNN scans first, reading a quarter
// of the bytes in long sequential runs, before it re-scores exactly the few candidates that can
// still be in the answer.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/format/code_lists.h"

namespace posetree {

// Section quantized_codes, little-endian:
//   0 u64 frame count N · 8 f32 error bound E · 12 u32 list count L · 16 zeros to 64 ·
//   128 f32 offsets · 128 f32 steps · (L + 1) u32 list positions, zero-padded to 64 bytes ·
//   N x 128 u8 codes
// The codes are in the order of section code_lists' runs (list 0's runs, then list 1's, ...), so a
// probed list is one contiguous block; list l's first code is at position positions[l]. Value d
// of a code stands for offset[d] + step[d] q[d]; every frame's copy lies within Euclidean
// distance E of its code, so an approximate distance to any query is within E of the exact one.
struct QuantizedCodes {
  std::vector<float> offset;             // 128
  std::vector<float> step;               // 128, each > 0
  float error_bound = 0;                 // E
  std::vector<std::uint32_t> positions;  // L + 1
  std::vector<std::uint8_t> codes;       // N x 128, in the lists' run order
  std::int64_t frames = 0;
};

// The distance of one 8-bit copy from its 128-float code, computed as the reader's check does
// (the quantizer takes its bound from it).
float quantized_copy_error(const std::uint8_t* copy, const float* code, const float* offset,
                           const float* step);

// The section's bytes.
std::string encode_quantized_codes(const QuantizedCodes& q);

// The section in a mapped file.
struct QuantizedCodesView {
  float error_bound = 0;
  const float* offset = nullptr;
  const float* step = nullptr;
  const std::uint32_t* positions = nullptr;  // L + 1
  const std::uint8_t* codes = nullptr;       // position p at codes + 128 p
};

// Checks the size against the index's frame count and `lists`, that the offsets, steps and bound
// are finite (steps > 0, E >= 0) and the positions follow the lists' runs; `codes` (N x 128
// float) are the index's own, against which every frame's bound is checked, so a bound that does
// not hold is refused rather than trusted.
Result<QuantizedCodesView> view_quantized_codes(std::string_view bytes, std::int64_t frames,
                                                const float* codes, const CodeListsView& lists);

}  // namespace posetree
