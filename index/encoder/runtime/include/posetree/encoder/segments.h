// Cutting clips into the LSTM's runs: a stretch of frames to code plus context on each side.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree::encoder {

// A clip's frames [first, first + count) in the pose array.
struct ClipSpan {
  std::int64_t first = 0;
  std::int64_t count = 0;
};

// The LSTMs read [input_begin, input_end); the frames [code_begin, code_end) get codes (and, in
// training, reconstruction losses). Both lie inside clip `clip`.
struct Segment {
  std::int64_t input_begin = 0;
  std::int64_t input_end = 0;
  std::int64_t code_begin = 0;
  std::int64_t code_end = 0;
  int clip = 0;
  int length() const { return static_cast<int>(input_end - input_begin); }
};

// Cuts each clip into runs of `segment` coded frames with up to `context` frames each side;
// phases[c] (0 <= phase < segment, empty = all 0) moves clip c's first cut earlier by that much.
std::vector<Segment> cut_segments(const std::vector<ClipSpan>& clips, int segment, int context,
                                  const std::vector<int>& phases = {});

}  // namespace posetree::encoder
