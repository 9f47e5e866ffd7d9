// The exemplar bookkeeping dense and sparse AP share: counts, progress, scikit-learn's stop test.
#pragma once

#include <cstdint>
#include <vector>

#include "posetree/abstraction/affinity_propagation.h"

namespace posetree {

class ApConvergence {
 public:
  ApConvergence(std::int64_t n, const ApOptions& options)
      : options_(options), is_exemplar_(static_cast<std::size_t>(n), 0) {}

  // Records iteration `it` (0-based), where point k is an exemplar iff exemplar(k); reports
  // progress; true once scikit-learn's test holds: from iteration convergence_iter on, the last
  // convergence_iter exemplar sets (convergence_iter - 1 transitions) are equal and not empty.
  template <class IsExemplar>
  bool record(int it, IsExemplar&& exemplar, ApResult& out) {
    std::int64_t changes = 0, count = 0;
    for (std::size_t k = 0; k < is_exemplar_.size(); ++k) {
      const char e = exemplar(static_cast<std::int64_t>(k));
      changes += e != is_exemplar_[k];
      count += e;
      is_exemplar_[k] = e;
    }
    unchanged_ = changes == 0 ? unchanged_ + 1 : 0;
    out.iterations = it + 1;
    if (options_.progress) options_.progress(ApProgress{it + 1, count, changes});
    out.converged =
        it >= options_.convergence_iter && unchanged_ >= options_.convergence_iter - 1 && count > 0;
    return out.converged;
  }

  // The points that were exemplars at the last recorded iteration, in order.
  std::vector<std::int64_t> candidates() const {
    std::vector<std::int64_t> out;
    for (std::size_t k = 0; k < is_exemplar_.size(); ++k) {
      if (is_exemplar_[k]) out.push_back(static_cast<std::int64_t>(k));
    }
    return out;
  }

 private:
  const ApOptions& options_;
  std::vector<char> is_exemplar_;
  int unchanged_ = 0;  // consecutive iterations whose exemplar set equals the previous one's
};

}  // namespace posetree
