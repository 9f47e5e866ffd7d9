// The abstraction stage's similarity: two poses are alike only when every joint is close.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

// s(a, b) = -max over the 16 joints v of |a_v - b_v| (Euclidean, metres); a and b are 48 floats.
float pose_similarity(const float* a, const float* b);

// The dense n x n similarity matrix of n poses, row-major, 0 on the diagonal, symmetric.
std::vector<float> similarity_matrix(const float* poses, std::int64_t n, int threads);

// Median of the off-diagonal entries of a symmetric n x n matrix of finite values (the mean of the
// two middle values when their count is even), computed in double; 0 when n < 2. A radix selection
// on `threads` threads; the triangle is not copied.
template <class T>
double off_diagonal_median(const T* s, std::int64_t n, int threads = 1);

}  // namespace posetree
