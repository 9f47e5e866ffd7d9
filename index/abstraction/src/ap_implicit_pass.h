// Dense AP with double messages and no responsibility matrix, with scikit-learn's arithmetic.
//
// scikit-learn's update r_t = λ r_{t-1} + (1 - λ)(s - y_t(i)) (s - y2_t(i) at the row's argmax
// I_t(i)), from r_0 = 0, unrolls to r_t(i,k) = α_t s(i,k) + c_t(i) at every column k that has
// never been the row's argmax (α_t = λ α_{t-1} + (1 - λ), c_t(i) = λ c_{t-1}(i) - (1 - λ) y_t(i)),
// equal to scikit-learn's value up to rounding (far less than `margin` below).
//
// Off the diagonal, r only enters the iteration through max(r, 0) (the column totals and the
// availabilities), so where r < 0 its exact value does not matter: max(r, 0) is exactly 0. The
// pass therefore keeps per row a short list of "tracked" columns whose r it updates exactly as
// scikit-learn does (r * λ + (s - y) * (1 - λ), the same operations): the diagonal, every column
// that has been the row's argmax, and every column whose closed form came within `margin` of 0.
// A column joins the list with its exact value replayed from the row's history (y, y2 and the
// argmax of every iteration so far). Every other column has r < 0, in scikit-learn too. With
// the column totals summed over the rows in order (numpy's axis-0 sum; its zero terms change
// nothing), the availabilities, and so the labels, are scikit-learn's bit for bit.
//
// The availabilities need no matrix either: a column k that row i does not track has had
// max(r(i,k), 0) = 0 in every iteration, so its availability went through scikit-learn's update
// a = a * λ - max(0 - t(k), 0) * (1 - λ) from 0, the same operations for every such row: one
// value g(k) per column, to the bit. Tracked columns carry their own a (a column joins with g).
//
// An iteration need not even read all of S: g <= 0 (it starts at 0 and only drops), so an
// untracked column's a + s is at most s. Each row keeps its largest s (off the diagonal) sorted,
// its "candidates"; the row's max and runner-up of a + s are final once the next candidate's s is
// below the runner-up, and the columns whose closed form nears 0 (s above a threshold) are a prefix
// of the same list. Only when a row runs past its list does it read its whole row of S, and its
// list then doubles. Per row and iteration that is the tracked columns plus the candidates down to
// the runner-up (3 to 9 on average on the CMU subsets; of 5.2 M rows over 200 iterations of all
// 25,932 frames, 952 ran past 64) instead of n, with the same operations on every value
// that reaches the labels, so the bits do not change.
//
// Dense AP holds S (4 bytes a pair) plus, per point, its candidates (8 bytes each), its tracked
// columns (about 5 on the CMU subsets, at most 216 over all 25,932 frames) and 24 bytes an
// iteration of history.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

class ApImplicitPass {
 public:
  // candidates: the length of every row's first list of largest similarities.
  ApImplicitPass(std::int64_t n, double damping, int threads,
                 std::int64_t candidates = kCandidates);

  // The first responsibilities (from a = 0) and their column totals. s: n x n row-major, with the
  // preference and noise on it.
  void start(const float* s);

  // One iteration: a <- damping * a + (1 - damping) * new availabilities from the current
  // responsibilities; exemplar[k] = a(k,k) + r(k,k) > 0; then, when `next` is set, the next
  // responsibilities and their column totals.
  void iterate(const float* s, bool next, std::vector<char>& exemplar);

  // Row i of the current responsibilities: exact where tracked, the closed form elsewhere.
  void responsibility_row(const float* s, std::int64_t i, double* r) const;
  // Row i of the current availabilities (scikit-learn's to the bit).
  void availabilities(std::int64_t i, double* a) const;

  // The largest number of tracked columns of any row, and their number over all rows.
  std::size_t longest_list() const;
  std::size_t tracked_columns() const;
  // How often a row ran past its candidates and read its whole row of S.
  std::int64_t full_rows() const { return full_rows_; }

  static constexpr std::int64_t kCandidates = 64;

  static constexpr std::int64_t kBlocks = 16;  // row blocks, spread over the threads

  struct Entry {
    std::int64_t column;
    double value;  // r(i, column)
    double a = 0;  // a(i, column)
  };
  struct Step {  // one iteration of a row's responsibility update
    double y, y2;
    std::int64_t best;
  };
  struct Candidate {
    float s;
    std::int32_t column;
  };
  struct Scratch {  // one thread's: tracked-column flags and a row to select candidates from
    std::vector<char> tracked;
    std::vector<Candidate> row;
    std::vector<float> sample;          // every few similarities of a row, for a threshold
    std::vector<std::int64_t> reach;    // a row's columns at or above that threshold
    std::vector<std::int64_t> joining;  // a row's columns joining its list
    std::int64_t full_rows = 0;
  };

 private:
  void row(const float* s, std::int64_t i, bool next, Scratch& scratch, char& exemplar);
  // The row's largest and runner-up a + s and its first argmax, from the candidates when they
  // reach far enough, else from the whole row (whose candidates then double).
  void top_of_row(const float* s, std::int64_t i, Scratch& scratch, double& y, double& y2,
                  std::int64_t& best);
  // The `count` largest s of row i off the diagonal, largest first (ties: lower column first).
  void select_candidates(const float* s, std::int64_t i, std::int64_t count, Scratch& scratch);
  // Appends the k in [from, to) with s[k] >= low.
  void near_zero_of_row(const float* s, std::int64_t from, std::int64_t to, float low,
                        std::vector<std::int64_t>& out) const;
  // From a row's a + s (y, y2: its largest and runner-up; best: its first argmax): the next
  // responsibilities (history, c, tracked values), then the columns whose closed form nears 0 join
  // the list, and the row's terms of the next column totals. scratch.tracked flags the row's
  // tracked columns on entry and is clear on return.
  void next_row(const float* s, std::int64_t i, double y, double y2, std::int64_t best,
                Scratch& scratch);
  void gather_full_rows();  // full_rows_ += every thread's count
  void combine();           // totals_ (and drop_) from every row's terms, rows in order

  std::int64_t n_;
  double keep_, take_;
  int threads_;
  double alpha_ = 0;                          // α_t of the current responsibilities
  double next_alpha_ = 0;                     // α_{t+1}
  std::vector<double> c_;                     // c_t(i)
  std::vector<double> scale_;                 // per row: max |s(i,k)|, for the margin
  std::vector<double> y_scale_;               // per row: max |y_t(i)| so far, for the margin
  std::vector<std::vector<Entry>> tracked_;   // per row, by column: exact r_t(i,k)
  std::vector<std::vector<Step>> history_;    // per row: every iteration's y, y2, argmax
  std::vector<std::vector<Entry>> positive_;  // per row: (k, r(i,k)) where r > 0, and (i, r(i,i))
  std::vector<double> totals_;  // t(k): sum of max(r(i,k), 0) over i != k, plus r(k,k)
  std::vector<double> drop_;    // max(0 - t(k), 0) * (1 - damping): an untracked column's drop
  std::vector<double> g_;       // a(i,k) of every row i that does not track column k
  std::vector<std::vector<Candidate>> candidates_;  // per row: its largest s, largest first
  std::vector<float> beyond_;     // per row: the largest s not among its candidates (-inf: none)
  std::vector<Scratch> scratch_;  // per block of rows a thread starts at
  std::int64_t first_candidates_;
  std::int64_t full_rows_ = 0;
};

}  // namespace posetree
