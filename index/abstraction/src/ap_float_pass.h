// Dense AP's iterations with float32 messages: one pass over the rows an iteration that updates
// the availabilities, the next responsibilities and those responsibilities' column totals.
#pragma once

#include <cstdint>
#include <vector>

#include "ap_kernels.h"

namespace posetree {

// The buffers the pass reuses (no n-sized allocation an iteration). The column totals are
// summed in double over fixed row blocks, then the blocks in order: the same result for any
// number of threads. Memory traffic: 20 bytes a pair an iteration (S read, R and A read and
// written), against 24 with a separate pass for the totals; AVX2 where the CPU has it.
class ApFloatPass {
 public:
  ApFloatPass(std::int64_t n, int threads);

  // Sums the column totals of m.r; once, after the first responsibilities.
  void start(const ApMatrices<float, float>& m);

  // One iteration: a <- damping * a + (1 - damping) * new availabilities from the totals;
  // exemplar[k] = a(k,k) + r(k,k) > 0; then, when `next` is set, the next iteration's
  // responsibilities and their column totals.
  void iterate(ApMatrices<float, float>& m, double damping, bool next, std::vector<char>& exemplar);

  static constexpr std::int64_t kBlocks = 16;  // row blocks, each with its partial totals

 private:
  void combine();  // totals_ from the blocks' partial totals

  std::int64_t n_;
  int threads_;
  std::vector<float> totals_;    // t(k): sum of max(r(i,k), 0) over i != k, plus r(k,k)
  std::vector<double> partial_;  // kBlocks x n: each block's share of the next totals
  std::vector<float> sum_;       // kBlocks x n: a + s of a row (one row per thread is used)
};

}  // namespace posetree
