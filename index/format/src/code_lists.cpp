#include "posetree/format/code_lists.h"

#include <cmath>
#include <cstring>

namespace posetree {
namespace {

constexpr std::size_t kHeader = 64;
constexpr int kDimension = 128;  // kCodeDimension, without index_contents.h

std::size_t padded(std::size_t bytes) {
  return (bytes + 63) / 64 * 64;
}

template <class T>
void put(std::string& out, std::size_t at, T v) {
  std::memcpy(out.data() + at, &v, sizeof v);  // the host is little-endian (npy.cpp)
}

template <class T>
T get(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

}  // namespace

std::string encode_code_lists(const CodeLists& l) {
  const std::size_t lists = l.list_start.empty() ? 0 : l.list_start.size() - 1;
  const std::size_t starts_at = kHeader + lists * kDimension * 4;
  const std::size_t runs_at = starts_at + padded((lists + 1) * 4);
  std::string out(runs_at + l.runs.size() * sizeof(CodeRun), '\0');
  put<std::uint32_t>(out, 0, static_cast<std::uint32_t>(lists));
  put<std::uint32_t>(out, 4, static_cast<std::uint32_t>(l.runs.size()));
  put<std::uint64_t>(out, 8, static_cast<std::uint64_t>(l.frames));
  put<std::uint32_t>(out, 16, l.nprobe);
  put<std::uint32_t>(out, 20, l.min_candidates);
  std::memcpy(out.data() + kHeader, l.centroids.data(), l.centroids.size() * 4);
  std::memcpy(out.data() + starts_at, l.list_start.data(), l.list_start.size() * 4);
  std::memcpy(out.data() + runs_at, l.runs.data(), l.runs.size() * sizeof(CodeRun));
  return out;
}

Result<CodeListsView> view_code_lists(std::string_view bytes, std::int64_t frames) {
  if (bytes.size() < kHeader) return Error{"shorter than its header"};
  CodeListsView v;
  v.list_count = get<std::uint32_t>(bytes.data());
  v.run_count = get<std::uint32_t>(bytes.data() + 4);
  const auto n = get<std::uint64_t>(bytes.data() + 8);
  v.nprobe = get<std::uint32_t>(bytes.data() + 16);
  v.min_candidates = get<std::uint32_t>(bytes.data() + 20);
  if (n != static_cast<std::uint64_t>(frames))
    return Error{"made for " + std::to_string(n) + " frames, not " + std::to_string(frames)};
  if (v.list_count == 0 || v.list_count > frames || v.run_count < v.list_count ||
      v.run_count > frames)
    return Error{"list or run count out of range"};
  if (v.nprobe == 0 || v.nprobe > v.list_count || v.min_candidates > frames)
    return Error{"nprobe or min_candidates out of range"};
  const std::size_t starts_at = kHeader + std::size_t{v.list_count} * kDimension * 4;
  const std::size_t runs_at = starts_at + padded((std::size_t{v.list_count} + 1) * 4);
  if (bytes.size() != runs_at + std::size_t{v.run_count} * sizeof(CodeRun))
    return Error{"size disagrees with its counts"};
  v.centroids = reinterpret_cast<const float*>(bytes.data() + kHeader);
  v.list_start = reinterpret_cast<const std::uint32_t*>(bytes.data() + starts_at);
  v.runs = reinterpret_cast<const CodeRun*>(bytes.data() + runs_at);
  for (std::size_t i = 0; i < std::size_t{v.list_count} * kDimension; ++i) {
    if (!std::isfinite(v.centroids[i])) return Error{"a centroid is NaN or infinite"};
  }
  if (v.list_start[0] != 0 || v.list_start[v.list_count] != v.run_count)
    return Error{"list starts do not span the runs"};
  for (std::uint32_t l = 0; l < v.list_count; ++l) {
    if (v.list_start[l] > v.list_start[l + 1]) return Error{"list starts are not sorted"};
  }
  // The runs tile the frames: each frame is in exactly one run (a frame scored twice could be
  // returned twice).
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(frames), 0);
  std::uint64_t covered = 0;
  for (std::uint32_t r = 0; r < v.run_count; ++r) {
    const CodeRun run = v.runs[r];
    covered += run.count;
    if (run.count == 0 || std::uint64_t{run.first} + run.count > n)
      return Error{"run " + std::to_string(r) + " is empty or past the frames"};
    for (std::uint32_t f = run.first; f < run.first + run.count; ++f) {
      if (seen[f]++) return Error{"frame " + std::to_string(f) + " is in two runs"};
    }
  }
  if (covered != n) return Error{"runs cover " + std::to_string(covered) + " of the frames"};
  return v;
}

}  // namespace posetree
