#include "posetree/format/quantized_codes.h"

#include <cmath>
#include <cstring>

namespace posetree {
namespace {

constexpr std::size_t kHeader = 64;
constexpr int kDimension = 128;  // kCodeDimension, without index_contents.h
constexpr std::size_t kTables = 2 * kDimension * 4;

std::size_t padded(std::size_t bytes) {
  return (bytes + 63) / 64 * 64;
}

// The squared distance of a copy from its code, in the quantizer's own order of float sums.
float copy_error(const std::uint8_t* q, const float* c, const float* offset, const float* step) {
  float lanes[8] = {};  // eight running sums, so the check vectorizes
  for (int d = 0; d < kDimension; d += 8) {
    for (int j = 0; j < 8; ++j) {
      const float e = offset[d + j] + step[d + j] * static_cast<float>(q[d + j]) - c[d + j];
      lanes[j] += e * e;
    }
  }
  float sum = 0;
  for (const float l : lanes) sum += l;
  return sum;
}

}  // namespace

float quantized_copy_error(const std::uint8_t* q, const float* c, const float* offset,
                           const float* step) {
  return std::sqrt(copy_error(q, c, offset, step));
}

std::string encode_quantized_codes(const QuantizedCodes& q) {
  const std::size_t codes_at = kHeader + kTables + padded(q.positions.size() * 4);
  std::string out(codes_at + q.codes.size(), '\0');
  const auto frames = static_cast<std::uint64_t>(q.frames);
  const auto lists = static_cast<std::uint32_t>(q.positions.empty() ? 0 : q.positions.size() - 1);
  std::memcpy(out.data(), &frames, 8);  // the host is little-endian (npy.cpp)
  std::memcpy(out.data() + 8, &q.error_bound, 4);
  std::memcpy(out.data() + 12, &lists, 4);
  std::memcpy(out.data() + kHeader, q.offset.data(), kDimension * 4);
  std::memcpy(out.data() + kHeader + kDimension * 4, q.step.data(), kDimension * 4);
  std::memcpy(out.data() + kHeader + kTables, q.positions.data(), q.positions.size() * 4);
  std::memcpy(out.data() + codes_at, q.codes.data(), q.codes.size());
  return out;
}

Result<QuantizedCodesView> view_quantized_codes(std::string_view bytes, std::int64_t frames,
                                                const float* codes, const CodeListsView& lists) {
  if (bytes.size() < kHeader + kTables) return Error{"shorter than its header"};
  std::uint64_t n = 0;
  std::uint32_t list_count = 0;
  std::memcpy(&n, bytes.data(), 8);
  std::memcpy(&list_count, bytes.data() + 12, 4);
  if (n != static_cast<std::uint64_t>(frames))
    return Error{"made for " + std::to_string(n) + " frames, not " + std::to_string(frames)};
  if (list_count != lists.list_count)
    return Error{"made for " + std::to_string(list_count) + " lists, not " +
                 std::to_string(lists.list_count)};
  const std::size_t codes_at = kHeader + kTables + padded((std::size_t{list_count} + 1) * 4);
  if (bytes.size() != codes_at + static_cast<std::size_t>(frames) * kDimension)
    return Error{"size is not its header, tables and N x 128 bytes"};
  QuantizedCodesView v;
  std::memcpy(&v.error_bound, bytes.data() + 8, 4);
  v.offset = reinterpret_cast<const float*>(bytes.data() + kHeader);  // 64-byte aligned section
  v.step = v.offset + kDimension;
  v.positions = reinterpret_cast<const std::uint32_t*>(bytes.data() + kHeader + kTables);
  v.codes = reinterpret_cast<const std::uint8_t*>(bytes.data() + codes_at);
  if (!std::isfinite(v.error_bound) || v.error_bound < 0) return Error{"bad error bound"};
  for (int d = 0; d < kDimension; ++d) {
    if (!std::isfinite(v.offset[d]) || !std::isfinite(v.step[d]) || !(v.step[d] > 0))
      return Error{"offset or step " + std::to_string(d) + " is not finite and positive"};
  }
  // Each list's block starts where the runs before it end; the bound is what makes the
  // re-scored answer exact, so it is checked for every frame, not taken on trust.
  const float bound_squared = v.error_bound * v.error_bound;
  std::uint64_t position = 0;
  for (std::uint32_t l = 0; l < list_count; ++l) {
    if (v.positions[l] != position)
      return Error{"list " + std::to_string(l) + " does not start after the list before it"};
    for (std::uint32_t r = lists.list_start[l]; r < lists.list_start[l + 1]; ++r) {
      const CodeRun run = lists.runs[r];
      for (std::uint32_t f = run.first; f < run.first + run.count; ++f, ++position) {
        if (!(copy_error(v.codes + position * kDimension, codes + std::size_t{f} * kDimension,
                         v.offset, v.step) <= bound_squared))
          return Error{"frame " + std::to_string(f) + " is further from its code than the bound"};
      }
    }
  }
  if (v.positions[list_count] != position) return Error{"the last list position is not N"};
  return v;
}

}  // namespace posetree
