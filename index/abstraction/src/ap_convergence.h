// The exemplar bookkeeping dense and sparse AP share: counts, progress, scikit-learn's stop test.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

class ApConvergence {
 public:
  // Over points [first, first + n) of this rank; the counts are summed over `exchange`'s ranks
  // (one all-reduce an iteration), so every rank reaches the same verdict.
  ApConvergence(std::int64_t n, const ApOptions& options, std::int64_t first = 0,
                RankExchange* exchange = nullptr)
      : options_(options),
        is_exemplar_(static_cast<std::size_t>(n), 0),
        first_(first),
        exchange_(exchange) {}

  // Records iteration `it` (0-based), where point k is an exemplar iff exemplar(k); reports
  // progress; true once scikit-learn's test holds: from iteration convergence_iter on, the last
  // convergence_iter exemplar sets (convergence_iter - 1 transitions) are equal and not empty.
  template <class IsExemplar>
  bool record(int it, IsExemplar&& exemplar, ApResult& out) {
    std::int64_t counts[2] = {0, 0};  // changes, exemplars
    for (std::size_t k = 0; k < is_exemplar_.size(); ++k) {
      const char e = exemplar(static_cast<std::int64_t>(k));
      counts[0] += e != is_exemplar_[k];
      counts[1] += e;
      is_exemplar_[k] = e;
    }
    if (exchange_) exchange_->sum(counts, 2);
    const std::int64_t changes = counts[0], count = counts[1];
    unchanged_ = changes == 0 ? unchanged_ + 1 : 0;
    out.iterations = it + 1;
    if (options_.progress) options_.progress(ApProgress{it + 1, count, changes});
    out.converged =
        it >= options_.convergence_iter && unchanged_ >= options_.convergence_iter - 1 && count > 0;
    return out.converged;
  }

  // This rank's points that were exemplars at the last recorded iteration, in order.
  std::vector<std::int64_t> candidates() const {
    std::vector<std::int64_t> out;
    for (std::size_t k = 0; k < is_exemplar_.size(); ++k) {
      if (is_exemplar_[k]) out.push_back(first_ + static_cast<std::int64_t>(k));
    }
    return out;
  }

  // The state a checkpoint keeps, and its restoration.
  const std::vector<char>& flags() const { return is_exemplar_; }
  int unchanged() const { return unchanged_; }
  void restore(std::vector<char> flags, int unchanged) {
    is_exemplar_ = std::move(flags);
    unchanged_ = unchanged;
  }

 private:
  const ApOptions& options_;
  std::vector<char> is_exemplar_;
  std::int64_t first_ = 0;
  RankExchange* exchange_ = nullptr;
  int unchanged_ = 0;  // consecutive iterations whose exemplar set equals the previous one's
};

}  // namespace posetree
