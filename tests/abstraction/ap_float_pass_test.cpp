// Dense AP with float32 messages (ap_float_pass.cpp, AVX2 where the CPU has it) against the same
// algorithm written out plainly, and against the double path on clusters it must find.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "test_support.h"

using namespace posetree;

namespace {

struct Plain {
  std::vector<std::vector<char>> exemplars;  // per iteration
  std::vector<std::int64_t> labels;
};

// scikit-learn's iteration on whole float32 matrices; the column totals summed as ApFloatPass
// documents (in double over 16 row blocks in row order, then the blocks in order), no noise.
Plain plain_float_ap(std::vector<float> s, std::int64_t n, float preference, double damping,
                     int iterations) {
  const float keep = static_cast<float>(damping), take = static_cast<float>(1 - damping);
  for (std::int64_t k = 0; k < n; ++k) s[k * n + k] = preference;
  std::vector<float> r(s.size(), 0.0f), a(s.size(), 0.0f), t(n);
  Plain out;
  for (int it = 0; it < iterations; ++it) {
    for (std::int64_t i = 0; i < n; ++i) {
      std::int64_t best = 0;
      for (std::int64_t k = 1; k < n; ++k) {
        if (a[i * n + k] + s[i * n + k] > a[i * n + best] + s[i * n + best]) best = k;
      }
      const float y = a[i * n + best] + s[i * n + best];
      float y2 = -std::numeric_limits<float>::infinity();
      for (std::int64_t k = 0; k < n; ++k) {
        if (k != best) y2 = std::max(y2, a[i * n + k] + s[i * n + k]);
      }
      for (std::int64_t k = 0; k < n; ++k) {
        const float m = k == best ? y2 : y;
        r[i * n + k] = r[i * n + k] * keep + (s[i * n + k] - m) * take;
      }
    }
    for (std::int64_t k = 0; k < n; ++k) {
      double total = 0;
      for (int b = 0; b < 16; ++b) {
        double block = 0;
        for (std::int64_t i = b * n / 16; i < (b + 1) * n / 16; ++i) {
          block += i == k ? r[i * n + k] : std::max(r[i * n + k], 0.0f);
        }
        total = b == 0 ? block : total + block;
      }
      t[k] = static_cast<float>(total);
    }
    std::vector<char> e(n);
    for (std::int64_t i = 0; i < n; ++i) {
      for (std::int64_t k = 0; k < n; ++k) {
        const float rk = r[i * n + k];
        const float drop = i == k ? rk - t[k] : std::max(std::max(rk, 0.0f) - t[k], 0.0f);
        a[i * n + k] = a[i * n + k] * keep - drop * take;
      }
      e[i] = a[i * n + i] + r[i * n + i] > 0;
    }
    out.exemplars.push_back(e);
  }
  // scikit-learn's labelling: nearest candidate, each cluster's best member, nearest again.
  std::vector<std::int64_t> ex;
  for (std::int64_t k = 0; k < n; ++k) {
    if (out.exemplars.back()[k]) ex.push_back(k);
  }
  const auto nearest = [&](std::int64_t i) {
    std::size_t b = 0;
    for (std::size_t j = 1; j < ex.size(); ++j) {
      if (s[i * n + ex[j]] > s[i * n + ex[b]]) b = j;
    }
    return b;
  };
  std::vector<std::vector<std::int64_t>> members(ex.size());
  for (std::int64_t i = 0; i < n; ++i) {
    const auto self = std::find(ex.begin(), ex.end(), i);
    members[self != ex.end() ? static_cast<std::size_t>(self - ex.begin()) : nearest(i)].push_back(
        i);
  }
  for (std::size_t c = 0; c < ex.size(); ++c) {
    float best_sum = -std::numeric_limits<float>::infinity();
    for (std::int64_t j : members[c]) {
      float sum = 0;
      for (std::int64_t row : members[c]) sum += s[row * n + j];
      if (sum > best_sum) {
        best_sum = sum;
        ex[c] = j;
      }
    }
  }
  for (std::int64_t i = 0; i < n; ++i) {
    const auto self = std::find(ex.begin(), ex.end(), i);
    out.labels.push_back(self != ex.end() ? i : ex[nearest(i)]);
  }
  return out;
}

}  // namespace

TEST_CASE("float-message AP equals the plain algorithm iteration by iteration", "[ap]") {
  // n not a multiple of 8 or 16: the vector loops' tails and uneven row blocks are exercised.
  for (const std::int64_t n : {37, 203}) {
    for (const double damping : {0.5, 0.8}) {
      INFO("n " << n << " damping " << damping);
      const std::vector<float> s =
          posetree::test::random_similarities(n, static_cast<std::uint32_t>(n));
      ApOptions o;
      o.messages = ApMessages::kFloat;
      o.sklearn_noise = false;
      o.preference = -20.0;
      o.damping = damping;
      o.max_iter = 60;
      std::vector<ApProgress> seen;
      o.progress = [&](const ApProgress& p) { seen.push_back(p); };
      const ApResult ours = affinity_propagation(s, n, o).value();
      const Plain plain = plain_float_ap(s, n, -20.0f, damping, ours.iterations);
      REQUIRE(seen.size() == plain.exemplars.size());
      for (std::size_t it = 0; it < seen.size(); ++it) {
        std::int64_t count = 0, changes = 0;
        for (std::int64_t k = 0; k < n; ++k) {
          count += plain.exemplars[it][k];
          changes += it > 0 && plain.exemplars[it][k] != plain.exemplars[it - 1][k];
        }
        if (it == 0) changes = count;  // the first iteration compares with "no exemplars"
        CHECK(seen[it].exemplars == count);
        CHECK(seen[it].changes == changes);
      }
      CHECK(ours.labels == plain.labels);
    }
  }
}

TEST_CASE("float-message AP does not depend on the thread count", "[ap]") {
  const std::int64_t n = 203;
  const std::vector<float> s = posetree::test::random_similarities(n, 7);
  ApOptions o;
  o.messages = ApMessages::kFloat;
  o.threads = 1;
  const ApResult one = affinity_propagation(s, n, o).value();
  for (int threads : {2, 3, 16, 40}) {  // 40: more threads than row blocks
    o.threads = threads;
    const ApResult again = affinity_propagation(s, n, o).value();
    CHECK(again.labels == one.labels);
    CHECK(again.iterations == one.iterations);
  }
}

TEST_CASE("float-message AP gives the double path's labels on clear clusters", "[ap]") {
  const std::int64_t n = 203;
  const std::vector<float> s = posetree::test::random_similarities(n, 11);
  ApOptions o;
  o.preference = -60.0;
  const ApResult twice = affinity_propagation(s, n, o).value();
  o.messages = ApMessages::kFloat;
  const ApResult once = affinity_propagation(s, n, o).value();
  CHECK(twice.exemplars.size() >= 2);
  CHECK(once.labels == twice.labels);
  CHECK(once.iterations == twice.iterations);
}
