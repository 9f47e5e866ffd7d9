#include "ap_kernels.h"

#include <algorithm>
#include <limits>

#include "parallel_blocks.h"

namespace posetree {
namespace {

// numpy's argmax: the first index of the largest value.
template <class T>
std::int64_t first_argmax(const T* v, std::int64_t count) {
  std::int64_t best = 0;
  for (std::int64_t k = 1; k < count; ++k) {
    if (v[k] > v[best]) best = k;
  }
  return best;
}

// The largest of v[0, count), -inf when empty; four lanes, since max is exact in any order.
template <class T>
T max_of(const T* v, std::int64_t count) {
  T lane[4];
  std::fill(lane, lane + 4, -std::numeric_limits<T>::infinity());
  std::int64_t k = 0;
  for (; k + 4 <= count; k += 4) {
    for (int j = 0; j < 4; ++j) lane[j] = v[k + j] > lane[j] ? v[k + j] : lane[j];
  }
  for (; k < count; ++k) lane[0] = v[k] > lane[0] ? v[k] : lane[0];
  return std::max(std::max(lane[0], lane[1]), std::max(lane[2], lane[3]));
}

// Index into `exemplars` of the one most similar to point i (first on ties, as numpy).
template <class S, class M>
std::int64_t nearest(const ApMatrices<S, M>& m, std::int64_t i,
                     const std::vector<std::int64_t>& exemplars) {
  const S* row = m.s.data() + i * m.n;
  std::size_t best = 0;
  for (std::size_t k = 1; k < exemplars.size(); ++k) {
    if (row[exemplars[k]] > row[exemplars[best]]) best = k;
  }
  return static_cast<std::int64_t>(best);
}

template <class S, class M>
std::vector<std::int64_t> assign(const ApMatrices<S, M>& m,
                                 const std::vector<std::int64_t>& exemplars, int threads) {
  std::vector<std::int64_t> c(static_cast<std::size_t>(m.n));
  parallel_blocks(m.n, threads, [&](std::int64_t begin, std::int64_t end) {
    for (std::int64_t i = begin; i < end; ++i) c[i] = nearest(m, i, exemplars);
  });
  for (std::size_t k = 0; k < exemplars.size(); ++k) c[exemplars[k]] = static_cast<std::int64_t>(k);
  return c;
}

}  // namespace

template <class S, class M>
void update_responsibilities(ApMatrices<S, M>& m, double damping, int threads) {
  const std::int64_t n = m.n;
  const M keep = static_cast<M>(damping);
  const M take = static_cast<M>(1 - damping);
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    std::vector<M> sum(static_cast<std::size_t>(n));
    for (std::int64_t i = begin; i < end; ++i) {
      const S* s = m.s.data() + i * n;
      const M* a = m.a.data() + i * n;
      M* r = m.r.data() + i * n;
      for (std::int64_t k = 0; k < n; ++k) sum[k] = a[k] + static_cast<M>(s[k]);
      const M y = max_of(sum.data(), n);
      const std::int64_t best = std::find(sum.begin(), sum.end(), y) - sum.begin();
      // The runner-up excludes only position `best`, so a tie for the maximum gives y2 == y.
      const M y2 = std::max(max_of(sum.data(), best), max_of(sum.data() + best + 1, n - best - 1));
      const M r_best = r[best];
      for (std::int64_t k = 0; k < n; ++k) r[k] = r[k] * keep + (static_cast<M>(s[k]) - y) * take;
      r[best] = r_best * keep + (static_cast<M>(s[best]) - y2) * take;
    }
  });
}

template <class S, class M>
void update_availabilities(ApMatrices<S, M>& m, double damping, int threads) {
  const std::int64_t n = m.n;
  const M keep = static_cast<M>(damping);
  const M take = static_cast<M>(1 - damping);
  parallel_blocks(n, threads, [&](std::int64_t begin, std::int64_t end) {
    // Column sums run down the rows in order, as numpy's axis-0 sum does, for identical rounding.
    std::vector<M> total(static_cast<std::size_t>(end - begin), M(0));
    M* t = total.data() - begin;  // indexed by column
    for (std::int64_t i = 0; i < n; ++i) {
      const M* r = m.r.data() + i * n;
      const std::int64_t diag = std::clamp(i, begin, end);  // split at the diagonal, if here
      for (std::int64_t k = begin; k < diag; ++k) t[k] += std::max(r[k], M(0));
      if (diag == i && i < end) t[i] += r[i];
      for (std::int64_t k = std::max(diag, i + 1); k < end; ++k) t[k] += std::max(r[k], M(0));
    }
    // scikit-learn keeps -a_new: max(r+ - total, 0) off the diagonal, r(k,k) - total on it.
    for (std::int64_t i = 0; i < n; ++i) {
      const M* r = m.r.data() + i * n;
      M* a = m.a.data() + i * n;
      const std::int64_t diag = std::clamp(i, begin, end);
      for (std::int64_t k = begin; k < diag; ++k) {
        a[k] = a[k] * keep - std::max(std::max(r[k], M(0)) - t[k], M(0)) * take;
      }
      if (diag == i && i < end) a[i] = a[i] * keep - (r[i] - t[i]) * take;
      for (std::int64_t k = std::max(diag, i + 1); k < end; ++k) {
        a[k] = a[k] * keep - std::max(std::max(r[k], M(0)) - t[k], M(0)) * take;
      }
    }
  });
}

template <class S, class M>
std::vector<std::int64_t> exemplar_labels(const ApMatrices<S, M>& m,
                                          const std::vector<std::int64_t>& candidates,
                                          int threads) {
  std::vector<std::int64_t> exemplars = candidates;
  const std::vector<std::int64_t> first = assign(m, exemplars, threads);
  std::vector<std::vector<std::int64_t>> members(exemplars.size());
  for (std::int64_t i = 0; i < m.n; ++i) members[first[i]].push_back(i);
  std::vector<S> sums;  // in S's precision, as numpy sums S's own dtype
  for (std::size_t k = 0; k < exemplars.size(); ++k) {
    const std::vector<std::int64_t>& ii = members[k];
    // The member with the largest summed similarity to its cluster; rows summed in order.
    sums.assign(ii.size(), S(0));
    for (std::int64_t row : ii) {
      const S* s = m.s.data() + row * m.n;
      for (std::size_t j = 0; j < ii.size(); ++j) sums[j] += s[ii[j]];
    }
    exemplars[k] = ii[first_argmax(sums.data(), static_cast<std::int64_t>(sums.size()))];
  }
  const std::vector<std::int64_t> second = assign(m, exemplars, threads);
  std::vector<std::int64_t> labels(static_cast<std::size_t>(m.n));
  for (std::int64_t i = 0; i < m.n; ++i) labels[i] = exemplars[second[i]];
  return labels;
}

template void update_responsibilities(ApMatrices<float, float>&, double, int);
template void update_availabilities(ApMatrices<float, float>&, double, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<float, float>&,
                                                   const std::vector<std::int64_t>&, int);
template void update_responsibilities(ApMatrices<float, double>&, double, int);
template void update_availabilities(ApMatrices<float, double>&, double, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<float, double>&,
                                                   const std::vector<std::int64_t>&, int);
template void update_responsibilities(ApMatrices<double, double>&, double, int);
template void update_availabilities(ApMatrices<double, double>&, double, int);
template std::vector<std::int64_t> exemplar_labels(const ApMatrices<double, double>&,
                                                   const std::vector<std::int64_t>&, int);

}  // namespace posetree
