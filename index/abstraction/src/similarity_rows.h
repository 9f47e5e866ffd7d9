// Rows of the dense similarity matrix, 16 poses at a time with AVX-512 or AVX2 where the CPU has
// them; every entry has the bits pose_similarity gives (same operations, same order, no FMA).
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

// Poses per block of the layout the kernels read.
constexpr int kBlockLanes = 16;

// Rows one similarity_rows call handles best: they share each block's loads.
constexpr int kRowsAtOnce = 4;

// The poses regrouped joint-major in blocks of 16: coordinate c of pose 16 b + l at
// [(b * kPoseFloats + c) * 16 + l], zeros past n.
std::vector<float> pose_blocks(const float* poses, std::int64_t n);

// s[(i - first) * n + j] = pose_similarity(pose i, pose j) for first <= i < first + rows and
// i < j < n: s is row `first` of a row-major matrix with n columns (or a buffer of `rows` such
// rows).
void similarity_rows(const float* poses, const float* blocks, std::int64_t n, std::int64_t first,
                     int rows, float* s);

// The instruction sets similarity_rows may use; it takes the widest this CPU has.
enum class RowsKernel { kScalar, kAvx2, kAvx512 };

// Whether this CPU and build can run `kernel`.
bool rows_kernel_available(RowsKernel kernel);

// similarity_rows with a chosen kernel, so the tests can hold every one to pose_similarity.
void similarity_rows_with(RowsKernel kernel, const float* poses, const float* blocks,
                          std::int64_t n, std::int64_t first, int rows, float* s);

}  // namespace posetree
