// KNN's inverted file over the codes (section code_lists): k-means over short segments of
// consecutive frames, so every list is a few runs of consecutive frames.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/format/code_lists.h"

namespace posetree {

struct CodeListOptions {
  std::int64_t min_frames = 50'000;      // libraries below this keep the exact scan only
  int segment = 8;                       // consecutive frames of a clip clustered as one point
  int lists = 0;                         // 0: 2 sqrt(N)
  int iterations = 10;                   // Lloyd iterations (on a sample of 64 segments a list)
  std::uint32_t nprobe = 8;              // lists probed at least ...
  std::uint32_t min_candidates = 16384;  // ... and until this many frames are scored
  std::uint64_t seed = 1;
};

// The lists over `frames` codes of 128 floats, segments never crossing a clip; deterministic
// for a seed.
CodeLists build_code_lists(const float* codes, std::int64_t frames,
                           const std::vector<ClipRecord>& clips, const CodeListOptions& options);

}  // namespace posetree
