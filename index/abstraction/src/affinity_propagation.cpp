#include "posetree/abstraction/affinity_propagation.h"

#include <sys/sysinfo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <type_traits>

#include "ap_convergence.h"
#include "ap_float_pass.h"
#include "ap_implicit_pass.h"
#include "ap_kernels.h"
#include "populated_zeros.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/skeleton16.h"
#include "sklearn_noise.h"

namespace posetree {
namespace {

Error bad_option(const std::string& field, const std::string& rule, double got) {
  char value[64];
  // The shortest digits that read back as `got`, so 0.4 prints as 0.4.
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(value, sizeof value, "%.*g", digits, got);
    if (std::strtod(value, nullptr) == got) break;
  }
  return Error{field + " must be " + rule + ", got " + value};
}

// scikit-learn's shortcut: with all similarities and preferences equal, AP is not run.
template <class T>
bool all_similarities_equal(const std::vector<T>& s, std::int64_t n) {
  const T first = s[1];
  for (std::int64_t i = 0; i < n; ++i) {
    for (std::int64_t k = 0; k < n; ++k) {
      if (i != k && !(s[i * n + k] == first)) return false;
    }
  }
  return true;
}

template <class T>
ApResult shortcut(const std::vector<T>& s, std::int64_t n, double preference) {
  ApResult out;
  out.preference = preference;
  out.converged = true;
  // As scikit-learn: compare with s(0, n-1); every point is its own exemplar, or all join point 0.
  const bool all_own = preference >= static_cast<double>(s[n - 1]);
  for (std::int64_t i = 0; i < n; ++i) out.labels.push_back(all_own ? i : 0);
  out.exemplars = all_own ? out.labels : std::vector<std::int64_t>{0};
  return out;
}

template <class T>
Status check_similarity(const std::vector<T>& s, std::int64_t n) {
  if (n < 1 || s.size() != static_cast<std::size_t>(n) * static_cast<std::size_t>(n)) {
    return Error{"similarity matrix: expected n x n entries for n = " + std::to_string(n) +
                 ", got " + std::to_string(s.size())};
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!std::isfinite(s[i])) {
      return Error{"similarity matrix: entry (" + std::to_string(i / n) + ", " +
                   std::to_string(i % n) + ") is not finite"};
    }
  }
  return Ok{};
}

template <class T>
double preference_of(const std::vector<T>& s, std::int64_t n, const ApOptions& options) {
  if (options.preference) return *options.preference;
  return options.delta * off_diagonal_median(s.data(), n, options.threads);
}

template <class S, class M>
Result<ApResult> run_dense(std::vector<S> similarity, std::int64_t n, const ApOptions& options) {
  if (Status ok = validate_ap_options(options); !ok) return ok.error();
  if (Status ok = check_similarity(similarity, n); !ok) return ok.error();
  ApMatrices<S, M> m;
  m.n = n;
  m.s = std::move(similarity);
  const double preference = preference_of(m.s, n, options);
  if (n == 1 || all_similarities_equal(m.s, n)) return shortcut(m.s, n, preference);
  constexpr bool kCanBeImplicit = std::is_same_v<S, float> && std::is_same_v<M, double>;
  const bool implicit = kCanBeImplicit && options.responsibilities == ApResponsibilities::kImplicit;
  // Implicit responsibilities keep neither R nor A as matrices (ap_implicit_pass.h).
  if (!implicit) {
    populated_zeros(m.r, m.s.size(), options.threads);
    populated_zeros(m.a, m.s.size(), options.threads);
  }
  for (std::int64_t k = 0; k < n; ++k) m.s[k * n + k] = static_cast<S>(preference);
  if (options.sklearn_noise) {
    add_sklearn_noise(m.s.data(), static_cast<std::int64_t>(m.s.size()), options.noise_seed,
                      options.threads);
  }

  ApResult out;
  out.preference = preference;
  ApConvergence convergence(n, options);
  // Iteration `it` is scikit-learn's responsibility then availability update; here the
  // availability pass of `it` also does the responsibilities of it + 1 row by row (the same
  // arithmetic, one pass less over the matrices). When `it` turns out to be the last, those extra
  // responsibilities are never read: the labels depend on S and the exemplars alone.
  std::vector<M> totals, next_totals;
  std::int64_t summed = 0;  // rows of R already in `totals` (the first thread's, from the row pass)
  std::vector<char> is_exemplar;
  // Implicit responsibilities: no R; its c, e and column totals live in the pass.
  std::optional<ApImplicitPass> implicit_pass;
  if constexpr (kCanBeImplicit) {
    if (implicit) {
      implicit_pass.emplace(n, options.damping, options.threads);
      implicit_pass->start(m.s.data());
    }
  }
  if (!implicit) update_responsibilities(m, options.damping, options.threads);
  // float messages: the column totals come out of the row pass too (ap_float_pass.h).
  std::optional<ApFloatPass> float_pass;
  if constexpr (std::is_same_v<M, float>) {
    float_pass.emplace(n, options.threads);
    float_pass->start(m);
  }
  for (int it = 0; it < options.max_iter; ++it) {
    const bool next = it + 1 < options.max_iter;
    if constexpr (std::is_same_v<M, float>) {
      float_pass->iterate(m, options.damping, next, is_exemplar);
    } else if (implicit) {
      if constexpr (kCanBeImplicit) {
        implicit_pass->iterate(m.s.data(), next, is_exemplar);
      }
    } else {
      column_totals(m, totals, summed, options.threads);
      summed = update_availabilities_fused(m, totals, options.damping, next, next_totals,
                                           is_exemplar, options.threads);
      totals.swap(next_totals);
    }
    const auto exemplar = [&](std::int64_t k) { return is_exemplar[k] != 0; };
    if (convergence.record(it, exemplar, out)) break;
  }
  const std::vector<std::int64_t> candidates = convergence.candidates();
  if (candidates.empty()) {
    out.labels.assign(static_cast<std::size_t>(n), -1);
    return out;
  }
  out.labels = exemplar_labels(m, candidates, options.threads);
  out.exemplars = out.labels;
  std::sort(out.exemplars.begin(), out.exemplars.end());
  out.exemplars.erase(std::unique(out.exemplars.begin(), out.exemplars.end()), out.exemplars.end());
  return out;
}

}  // namespace

Status validate_ap_options(const ApOptions& o) {
  if (!(o.damping >= 0.5 && o.damping < 1)) return bad_option("damping", "in [0.5, 1)", o.damping);
  if (o.convergence_iter < 1) {
    return bad_option("convergence_iter", "at least 1", o.convergence_iter);
  }
  if (o.max_iter < 1) return bad_option("max_iter", "at least 1", o.max_iter);
  if (o.threads < 1) return bad_option("threads", "at least 1", o.threads);
  if (o.checkpoint_every < 1)
    return bad_option("checkpoint_every", "at least 1", o.checkpoint_every);
  if (o.preference) {
    if (!std::isfinite(*o.preference)) return bad_option("preference", "finite", *o.preference);
  } else if (!(std::isfinite(o.delta) && o.delta > 0)) {
    return bad_option("delta", "finite and > 0", o.delta);
  }
  return Ok{};
}

std::uint64_t dense_ap_bytes(std::int64_t n, ApMessages messages,
                             ApResponsibilities responsibilities, int max_iter) {
  const auto points = static_cast<std::uint64_t>(std::max<std::int64_t>(n, 0));
  const std::uint64_t pairs = points * points;
  if (messages == ApMessages::kFloat) return 12 * pairs;                   // S, R and A in float
  if (responsibilities == ApResponsibilities::kStored) return 20 * pairs;  // R and A in double
  // S, and per point 24 B of history an iteration plus its candidates and tracked columns (4 KiB
  // covers them with room: 2.90 GB measured for all 25,932 CMU frames at 200 iterations).
  return 4 * pairs + points * (24 * static_cast<std::uint64_t>(std::max(max_iter, 0)) + 4096);
}

Result<ApResult> affinity_propagation(std::vector<float> similarity, std::int64_t n,
                                      const ApOptions& options) {
  if (options.messages == ApMessages::kFloat) {
    return run_dense<float, float>(std::move(similarity), n, options);
  }
  return run_dense<float, double>(std::move(similarity), n, options);
}

Result<ApResult> affinity_propagation(std::vector<double> similarity, std::int64_t n,
                                      const ApOptions& options) {
  return run_dense<double, double>(std::move(similarity), n, options);
}

Status check_poses(const float* poses, std::int64_t n, const std::string& source) {
  if (n < 1) return Error{source + ": no frames to cluster"};
  for (std::int64_t i = 0; i < n * kPoseFloats; ++i) {
    if (!std::isfinite(poses[i])) {
      return Error{source + ": frame " + std::to_string(i / kPoseFloats) + ", joint " +
                   std::string(kJointNames[(i % kPoseFloats) / 3]) + " is not finite"};
    }
  }
  return Ok{};
}

Result<ApResult> abstract_poses(const float* poses, std::int64_t n, const ApOptions& options,
                                const std::string& source) {
  if (Status ok = validate_ap_options(options); !ok) return ok.error();
  if (Status ok = check_poses(poses, n, source); !ok) return ok.error();
  return affinity_propagation(similarity_matrix(poses, n, options.threads), n, options);
}

bool dense_ap_fits(std::int64_t n) {
  struct sysinfo info {};
  sysinfo(&info);
  const std::uint64_t room = static_cast<std::uint64_t>(info.totalram) * info.mem_unit / 10 * 8;
  return dense_ap_bytes(n, ApMessages::kDouble) <= room;
}

int automatic_sparse_k(std::int64_t n) {
  constexpr std::int64_t kDenseMaxPoses = 30'000;  // S alone is 3.5 GiB there
  constexpr int kSparseK = 64;
  return n <= kDenseMaxPoses && dense_ap_fits(n) ? 0 : kSparseK;
}

}  // namespace posetree
