// The KNN search structure over the codes (section code_lists): an inverted file whose lists are
// runs of consecutive frames, so a probed list is scanned like the exact scan's runs.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// Section code_lists, little-endian:
//   0 u32 list count L · 4 u32 run count R · 8 u64 frame count N · 16 u32 nprobe ·
//   20 u32 min_candidates · 24 zeros to 64 · L x 128 float32 centroids ·
//   (L + 1) u32 list starts into the runs, zero-padded to 64 bytes · R x {u32 first, u32 count}
// List l is runs [start[l], start[l + 1]); the runs of all lists tile the N frames.
struct CodeRun {
  std::uint32_t first = 0;
  std::uint32_t count = 0;
};

// What the builder makes.
struct CodeLists {
  std::vector<float> centroids;           // L x 128
  std::vector<std::uint32_t> list_start;  // L + 1
  std::vector<CodeRun> runs;
  std::int64_t frames = 0;
  std::uint32_t nprobe = 0;          // lists probed at least ...
  std::uint32_t min_candidates = 0;  // ... and until this many frames are scored
};

// The section's bytes.
std::string encode_code_lists(const CodeLists& lists);

// The section in a mapped file, checked against the index's frame count.
struct CodeListsView {
  std::uint32_t list_count = 0;
  std::uint32_t run_count = 0;
  std::uint32_t nprobe = 0;
  std::uint32_t min_candidates = 0;
  const float* centroids = nullptr;
  const std::uint32_t* list_start = nullptr;
  const CodeRun* runs = nullptr;
};

// Checks sizes, counts, bounds, that the runs tile the frames and that centroids are finite;
// the error says what is wrong (the caller names the section).
Result<CodeListsView> view_code_lists(std::string_view bytes, std::int64_t frames);

}  // namespace posetree
