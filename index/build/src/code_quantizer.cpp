#include "posetree/build/code_quantizer.h"

#include <algorithm>
#include <cmath>

namespace posetree {
namespace {

constexpr int kDimension = 128;

}  // namespace

QuantizedCodes quantize_codes(const float* codes, std::int64_t frames, const CodeLists& lists) {
  QuantizedCodes q;
  q.frames = frames;
  q.offset.assign(kDimension, 0.0f);
  q.step.assign(kDimension, 1.0f);
  if (frames <= 0 || lists.list_start.empty()) return q;
  std::vector<float> highest(codes, codes + kDimension);
  q.offset.assign(codes, codes + kDimension);
  for (std::int64_t f = 1; f < frames; ++f) {
    for (int d = 0; d < kDimension; ++d) {
      q.offset[d] = std::min(q.offset[d], codes[f * kDimension + d]);
      highest[d] = std::max(highest[d], codes[f * kDimension + d]);
    }
  }
  for (int d = 0; d < kDimension; ++d)  // a constant dimension still gets a positive step
    q.step[d] = std::max((highest[d] - q.offset[d]) / 255.0f, 1e-30f);
  q.codes.resize(static_cast<std::size_t>(frames) * kDimension);
  float worst = 0;
  std::size_t position = 0;
  q.positions.push_back(0);
  for (std::size_t l = 0; l + 1 < lists.list_start.size(); ++l) {
    for (std::uint32_t r = lists.list_start[l]; r < lists.list_start[l + 1]; ++r) {
      const CodeRun run = lists.runs[r];
      for (std::int64_t f = run.first; f < std::int64_t{run.first} + run.count; ++f, ++position) {
        const float* c = codes + f * kDimension;
        std::uint8_t* out = q.codes.data() + position * kDimension;
        for (int d = 0; d < kDimension; ++d) {
          const float level = std::round((c[d] - q.offset[d]) / q.step[d]);
          out[d] = static_cast<std::uint8_t>(std::clamp(level, 0.0f, 255.0f));
        }
        worst = std::max(worst, quantized_copy_error(out, c, q.offset.data(), q.step.data()));
      }
    }
    q.positions.push_back(static_cast<std::uint32_t>(position));
  }
  // Rounded up, so the reader's check (the same float arithmetic, squared) holds for every frame.
  q.error_bound = worst * (1 + 1e-5f) + 1e-7f;
  return q;
}

}  // namespace posetree
