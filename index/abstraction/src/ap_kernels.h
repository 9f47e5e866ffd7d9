// The message updates and exemplar refinement of dense AP, in scikit-learn's order of operations.
#pragma once

#include <cstdint>
#include <vector>

namespace posetree {

// The three n x n row-major matrices of dense AP: similarities in S, messages in M.
template <class S, class M>
struct ApMatrices {
  std::int64_t n = 0;
  std::vector<S> s;  // similarities, preference on the diagonal
  std::vector<M> r;  // responsibilities
  std::vector<M> a;  // availabilities
};

// r <- damping * r + (1 - damping) * (s - max over other k' of (a + s)), rows over threads.
template <class S, class M>
void update_responsibilities(ApMatrices<S, M>& m, double damping, int threads);

// The column totals of scikit-learn's availability step: t(k) = r(k,k) + sum over i != k of
// max(r(i,k), 0), summed down the rows in order as numpy's axis-0 sum; column blocks over threads.
// Rows before `first_row` are already in t (first_row 0: t is cleared first).
template <class S, class M>
void column_totals(const ApMatrices<S, M>& m, std::vector<M>& t, std::int64_t first_row,
                   int threads);

// One pass over the rows: a <- damping * a + (1 - damping) * new availabilities from the totals
// `t`; exemplar[k] = a(k,k) + r(k,k) > 0 (the stopping test's state after this iteration); then,
// when `next` is set, the next iteration's responsibilities of the same row while it is in cache,
// and the first thread (rows 0 on, in order) sums its new rows into `next_t` as column_totals
// would. The same arithmetic in the same order as the separate updates, one pass less over the
// matrices: 44 instead of 60 bytes of memory traffic a pair an iteration, less the first thread's
// share of the totals pass. Rows over threads. Returns the rows summed into next_t.
template <class S, class M>
std::int64_t update_availabilities_fused(ApMatrices<S, M>& m, const std::vector<M>& t,
                                         double damping, bool next, std::vector<M>& next_t,
                                         std::vector<char>& exemplar, int threads);

// scikit-learn's labelling: nearest candidate, then each cluster's best member becomes its
// exemplar, then nearest exemplar again. Returns per point the index of its exemplar.
template <class S, class M>
std::vector<std::int64_t> exemplar_labels(const ApMatrices<S, M>& m,
                                          const std::vector<std::int64_t>& candidates, int threads);

}  // namespace posetree
