#include "posetree/encoder/segments.h"

#include <algorithm>

namespace posetree::encoder {

std::vector<Segment> cut_segments(const std::vector<ClipSpan>& clips, int segment, int context,
                                  const std::vector<int>& phases) {
  std::vector<Segment> out;
  for (std::size_t c = 0; c < clips.size(); ++c) {
    const std::int64_t begin = clips[c].first;
    const std::int64_t end = begin + clips[c].count;
    const int phase = phases.empty() ? 0 : phases[c];
    for (std::int64_t start = begin - phase; start < end; start += segment) {
      Segment s;
      s.code_begin = std::max(start, begin);
      s.code_end = std::min(start + segment, end);
      if (s.code_begin >= s.code_end) continue;
      s.input_begin = std::max(s.code_begin - context, begin);
      s.input_end = std::min(s.code_end + context, end);
      s.clip = static_cast<int>(c);
      out.push_back(s);
    }
  }
  return out;
}

}  // namespace posetree::encoder
