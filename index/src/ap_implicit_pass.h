// Dense AP with double messages and no responsibility matrix: R is rebuilt from S on the fly.
//
// scikit-learn's update r_t = λ r_{t-1} + (1 - λ)(s - y_t(i)) (s - y2_t(i) at the row's argmax
// I_t(i)), from r_0 = 0, unrolls to
//   r_t(i,k) = α_t s(i,k) + c_t(i) + e_t(i,k),   α_t = λ α_{t-1} + (1 - λ),
//   c_t(i) = λ c_{t-1}(i) - (1 - λ) y_t(i),
//   e_t(i,k) = λ e_{t-1}(i,k) + [k == I_t(i)] (1 - λ)(y_t(i) - y2_t(i)),
// where e is zero except at the columns that have been a row's argmax (a handful per row, kept
// as a short list). Equal to scikit-learn's r in real arithmetic; in floating point it rounds
// differently (about 1e-16 relative), so near-ties may resolve otherwise.
//
// One pass over the rows an iteration reads S (float) and A (double) and writes A: 20 bytes a
// pair of memory traffic instead of the stored-R pass's ~40. Per row: the new availabilities
// from r_t and the column totals, the exemplar test, the row's max / argmax / runner-up of a + s
// (the next c and e), then a second sweep over the row of S, still in cache, adds the next
// responsibilities' max(r, 0) (r itself on the diagonal) to the column totals. The totals are
// summed over fixed row blocks, then the blocks in order: the same for any number of threads.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

class ApImplicitPass {
 public:
  ApImplicitPass(std::int64_t n, double damping, int threads);

  // The first responsibilities (from a = 0) and their column totals. s: n x n row-major, with the
  // preference and noise on it.
  void start(const float* s);

  // One iteration: a <- damping * a + (1 - damping) * new availabilities from the current
  // responsibilities; exemplar[k] = a(k,k) + r(k,k) > 0; then, when `next` is set, the next
  // responsibilities (c, e) and their column totals.
  void iterate(const float* s, double* a, bool next, std::vector<char>& exemplar);

  // Row i of the current responsibilities, rebuilt (for tests).
  void responsibility_row(const float* s, std::int64_t i, double* r) const;

  // The largest number of columns any row's e list holds.
  std::size_t longest_list() const;

  static constexpr std::int64_t kBlocks = 16;  // row blocks, each with its partial totals

  struct Entry {
    std::int64_t column;
    double value;
  };

 private:
  void row(const float* s, double* a, std::int64_t i, bool next, double* sum, double* p,
           char& exemplar);
  // max(r, 0) of row i of the responsibilities with coefficient alpha (r(i,i) itself) into p.
  void add_totals(const float* s, std::int64_t i, double alpha, double* p) const;
  void combine();  // totals_ from the blocks' partial totals

  std::int64_t n_;
  double keep_, take_;
  int threads_;
  double alpha_ = 0;                   // α_t of the current responsibilities
  double next_alpha_ = 0;              // α_{t+1}
  std::vector<double> c_;              // c_t(i)
  std::vector<std::vector<Entry>> e_;  // per row, by column: e_t(i,k) where not zero
  std::vector<double> totals_;         // t(k): sum of max(r(i,k), 0) over i != k, plus r(k,k)
  std::vector<double> partial_;        // kBlocks x n: each block's share of the next totals
  std::vector<double> sum_;            // kBlocks x n: a + s of a row (one row per thread is used)
};

}  // namespace posetree
