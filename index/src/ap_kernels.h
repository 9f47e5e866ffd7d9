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

// a <- damping * a + (1 - damping) * new availabilities, column blocks over threads.
template <class S, class M>
void update_availabilities(ApMatrices<S, M>& m, double damping, int threads);

// scikit-learn's labelling: nearest candidate, then each cluster's best member becomes its
// exemplar, then nearest exemplar again. Returns per point the index of its exemplar.
template <class S, class M>
std::vector<std::int64_t> exemplar_labels(const ApMatrices<S, M>& m,
                                          const std::vector<std::int64_t>& candidates, int threads);

}  // namespace posetree
