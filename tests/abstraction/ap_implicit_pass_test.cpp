// Dense AP with implicit responsibilities (ap_implicit_pass.cpp: R as alpha * s + c(i) where it
// is negative, exact on a short per-row list) against the stored-R double path: R within
// rounding and A to the bit iteration by iteration, and the same labels on the fixture and on
// clear clusters.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "ap_implicit_pass.h"
#include "ap_kernels.h"
#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/npy.h"
#include "test_support.h"

using namespace posetree;

namespace {

ApOptions with(ApResponsibilities r, ApOptions o = {}) {
  o.responsibilities = r;
  return o;
}

}  // namespace

TEST_CASE("implicit responsibilities equal the stored ones iteration by iteration", "[ap]") {
  // n not a multiple of 4 or 16: the vector tails and uneven row blocks are exercised.
  // Candidate lists of 1 and 3 run out at once (whole rows read, lists doubling); 1000 never does.
  for (const std::int64_t n : {37, 203}) {
    for (const double damping : {0.5, 0.9}) {
      for (const int threads : {1, 2}) {
        for (const std::int64_t candidates :
             {std::int64_t{1}, std::int64_t{3}, ApImplicitPass::kCandidates, std::int64_t{1000}}) {
          INFO("n " << n << " damping " << damping << " threads " << threads << " candidates "
                    << candidates);
          ApMatrices<float, double> m;
          m.n = n;
          m.s = posetree::test::random_similarities(n, static_cast<std::uint32_t>(n) + 3);
          for (std::int64_t k = 0; k < n; ++k) m.s[k * n + k] = -20.0f;
          m.r.assign(m.s.size(), 0.0);
          m.a.assign(m.s.size(), 0.0);
          update_responsibilities(m, damping, threads);
          ApImplicitPass pass(n, damping, threads, candidates);
          pass.start(m.s.data());
          std::vector<double> a(m.s.size(), 0.0), r(static_cast<std::size_t>(n));
          std::vector<double> totals, next_totals;
          std::vector<char> stored_exemplar, implicit_exemplar;
          std::int64_t summed = 0;
          const auto same_r = [&] {
            double worst = 0;
            for (std::int64_t i = 0; i < n; ++i) {
              pass.responsibility_row(m.s.data(), i, r.data());
              for (std::int64_t k = 0; k < n; ++k) {
                const double want = m.r[i * n + k];
                worst = std::max(worst, std::abs(r[k] - want) / (1 + std::abs(want)));
              }
            }
            return worst;
          };
          CHECK(same_r() < 1e-12);
          for (int it = 0; it < 12; ++it) {
            INFO("iteration " << it);
            column_totals(m, totals, summed, threads);
            summed = update_availabilities_fused(m, totals, damping, true, next_totals,
                                                 stored_exemplar, threads);
            totals.swap(next_totals);
            pass.iterate(m.s.data(), true, implicit_exemplar);
            for (std::int64_t i = 0; i < n; ++i) pass.availabilities(i, a.data() + i * n);
            CHECK(implicit_exemplar == stored_exemplar);
            double worst_a = 0;
            for (std::size_t x = 0; x < a.size(); ++x) {
              worst_a = std::max(worst_a, std::abs(a[x] - m.a[x]) / (1 + std::abs(m.a[x])));
            }
            CHECK(worst_a < 1e-9);
            CHECK(a == m.a);  // scikit-learn's operations on the columns that matter: to the bit
            CHECK(same_r() < 1e-9);
          }
          CHECK(pass.longest_list() >= 2);  // the diagonal and at least one argmax
          if (candidates == 1) CHECK(pass.full_rows() > 0);
          if (candidates >= n) CHECK(pass.full_rows() == 0);
        }
      }
    }
  }
}

TEST_CASE("implicit responsibilities give the stored path's labels on the fixture", "[ap]") {
  Result<NpyArray<float>> s = read_npy_f32(test::source_path("tests/fixtures/ap_similarity.npy"));
  REQUIRE(s.ok());
  const std::int64_t n = s.value().shape[0];
  // The fixture's float32 cases (tests/fixtures/ap_cases.txt): preference and damping.
  const std::vector<std::pair<double, double>> cases = {
      {-0.12307648658752442, 0.5}, {-0.6153824329376221, 0.5}, {-0.12307648658752442, 0.9}};
  for (const auto& [preference, damping] : cases) {
    INFO("preference " << preference << " damping " << damping);
    ApOptions o;
    o.preference = preference;
    o.damping = damping;
    const ApResult stored =
        affinity_propagation(s.value().data, n, with(ApResponsibilities::kStored, o)).value();
    const ApResult implicit =
        affinity_propagation(s.value().data, n, with(ApResponsibilities::kImplicit, o)).value();
    CHECK(implicit.labels == stored.labels);
    CHECK(implicit.iterations == stored.iterations);
    CHECK(implicit.converged == stored.converged);
  }
}

TEST_CASE("implicit responsibilities give the stored path's labels on clear clusters", "[ap]") {
  for (const std::int64_t n : {61, 203, 450}) {
    for (const double preference : {-60.0, -15.0}) {
      INFO("n " << n << " preference " << preference);
      const std::vector<float> s =
          posetree::test::random_similarities(n, static_cast<std::uint32_t>(n) * 7, 0.8f);
      ApOptions o;
      o.preference = preference;
      const ApResult stored =
          affinity_propagation(s, n, with(ApResponsibilities::kStored, o)).value();
      const ApResult implicit =
          affinity_propagation(s, n, with(ApResponsibilities::kImplicit, o)).value();
      CHECK(stored.exemplars.size() >= 2);
      CHECK(implicit.labels == stored.labels);
      CHECK(implicit.iterations == stored.iterations);
    }
  }
}

TEST_CASE("implicit responsibilities do not depend on the thread count", "[ap]") {
  const std::int64_t n = 203;
  const std::vector<float> s = posetree::test::random_similarities(n, 5);
  ApOptions o = with(ApResponsibilities::kImplicit);
  o.threads = 1;
  const ApResult one = affinity_propagation(s, n, o).value();
  for (int threads : {2, 3, 16, 40}) {  // 40: more threads than row blocks
    o.threads = threads;
    const ApResult again = affinity_propagation(s, n, o).value();
    CHECK(again.labels == one.labels);
    CHECK(again.iterations == one.iterations);
  }
}
