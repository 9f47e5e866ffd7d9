// off_diagonal_median: the triangle_median of the matrix's own rows.
#include "posetree/abstraction/pose_similarity.h"
#include "triangle_median.h"

namespace posetree {

template <class T>
double off_diagonal_median(const T* s, std::int64_t n, int threads) {
  // The matrix is symmetric, so the upper triangle has the same median as all n(n-1) entries.
  return triangle_median<T>(n, threads,
                            [&](std::int64_t i, std::vector<T>&) { return s + i * n + i + 1; });
}

template double off_diagonal_median<float>(const float*, std::int64_t, int);
template double off_diagonal_median<double>(const double*, std::int64_t, int);

}  // namespace posetree
