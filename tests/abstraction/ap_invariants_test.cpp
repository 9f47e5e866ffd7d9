#include <catch2/catch.hpp>

#include <cmath>
#include <set>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

// Poses in three tight groups 10 m apart along x; the rest of each pose varies a little.
std::vector<float> three_groups(int per_group) {
  std::vector<float> poses;
  for (int g = 0; g < 3; ++g) {
    for (int p = 0; p < per_group; ++p) {
      for (int v = 0; v < kJointCount; ++v) {
        poses.push_back(10.0f * g + 0.01f * static_cast<float>(p % 4));
        poses.push_back(0.1f * static_cast<float>(v) + 0.003f * static_cast<float>(p % 3));
        poses.push_back(0.002f * static_cast<float>((p * 7 + v) % 5));
      }
    }
  }
  return poses;
}

std::vector<float> fixture_poses() {
  Result<NpyArray<float>> a = read_npy_f32(test::source_path("tests/fixtures/ap_poses.npy"));
  REQUIRE(a.ok());
  return a.value().data;
}

std::int64_t count(const std::vector<float>& poses) {
  return static_cast<std::int64_t>(poses.size() / kPoseFloats);
}

}  // namespace

TEST_CASE("AP finds three well separated groups", "[ap]") {
  const std::vector<float> poses = three_groups(12);
  ApOptions o;
  o.preference = -5.0;  // far above the -10 m between groups, far below within-group similarity
  Result<ApResult> r = abstract_poses(poses.data(), count(poses), o);
  REQUIRE(r.ok());
  REQUIRE(r.value().exemplars.size() == 3);
  CHECK(r.value().converged);
  for (std::int64_t i = 0; i < count(poses); ++i) {
    CHECK(r.value().labels[i] / 12 == i / 12);  // every pose's exemplar is in its own group
  }
}

TEST_CASE("AP results are the same for any thread count and run", "[ap]") {
  const std::vector<float> poses = fixture_poses();
  ApOptions o;
  o.threads = 1;
  const ApResult one = abstract_poses(poses.data(), count(poses), o).value();
  for (int threads : {2, 3, 7}) {
    o.threads = threads;
    for (int run = 0; run < 2; ++run) {
      const ApResult again = abstract_poses(poses.data(), count(poses), o).value();
      CHECK(again.labels == one.labels);
      CHECK(again.exemplars == one.exemplars);
      CHECK(again.iterations == one.iterations);
    }
  }
  o.messages = ApMessages::kFloat;
  o.threads = 1;
  const ApResult float_one = abstract_poses(poses.data(), count(poses), o).value();
  o.threads = 2;
  CHECK(abstract_poses(poses.data(), count(poses), o).value().labels == float_one.labels);
}

TEST_CASE("AP reports progress every iteration", "[ap]") {
  const std::vector<float> poses = fixture_poses();
  ApOptions o;
  std::vector<ApProgress> seen;
  o.progress = [&](const ApProgress& p) { seen.push_back(p); };
  const ApResult r = abstract_poses(poses.data(), count(poses), o).value();
  REQUIRE(static_cast<int>(seen.size()) == r.iterations);
  CHECK(seen.back().iteration == r.iterations);
  CHECK(seen.back().changes == 0);
  CHECK(seen.back().exemplars == static_cast<std::int64_t>(r.exemplars.size()));
}

TEST_CASE("AP on degenerate inputs follows scikit-learn", "[ap]") {
  const std::vector<float> poses = three_groups(1);
  Result<ApResult> single = abstract_poses(poses.data(), 1, ApOptions{});
  REQUIRE(single.ok());
  CHECK(single.value().labels == std::vector<std::int64_t>{0});
  CHECK(single.value().exemplars == std::vector<std::int64_t>{0});

  // Equal poses: all similarities 0 = delta * median, so each is its own exemplar (sklearn's rule).
  const std::vector<float> same(4 * kPoseFloats, 0.5f);
  Result<ApResult> equal = abstract_poses(same.data(), 4, ApOptions{});
  REQUIRE(equal.ok());
  CHECK(equal.value().exemplars == std::vector<std::int64_t>{0, 1, 2, 3});
  ApOptions low;
  low.preference = -1.0;  // below every similarity: one cluster, exemplar 0
  Result<ApResult> joined = abstract_poses(same.data(), 4, low);
  REQUIRE(joined.ok());
  CHECK(joined.value().labels == std::vector<std::int64_t>{0, 0, 0, 0});
  CHECK(joined.value().exemplars == std::vector<std::int64_t>{0});
}

TEST_CASE("AP refuses bad poses and similarities with the place named", "[ap]") {
  std::vector<float> poses = three_groups(2);
  poses[3 * kPoseFloats + 3 * kLWrist + 1] = NAN;
  CHECK_THAT(abstract_poses(poses.data(), count(poses), ApOptions{}, "p.npy").error().message,
             Contains("p.npy: frame 3, joint l_wrist is not finite"));
  CHECK_THAT(abstract_poses(poses.data(), 0, ApOptions{}, "p.npy").error().message,
             Contains("p.npy: no frames"));
  CHECK_THAT(affinity_propagation(std::vector<float>(6, 0.0f), 3, ApOptions{}).error().message,
             Contains("expected n x n entries for n = 3, got 6"));
  std::vector<double> s(9, -1.0);
  s[5] = INFINITY;
  CHECK_THAT(affinity_propagation(s, 3, ApOptions{}).error().message,
             Contains("entry (1, 2) is not finite"));
}

TEST_CASE("AP refuses bad parameters, naming the field", "[ap]") {
  const auto message = [](auto change) {
    ApOptions o;
    change(o);
    const Status s = validate_ap_options(o);
    return s.ok() ? std::string("ok") : s.error().message;
  };
  CHECK(message([](ApOptions&) {}) == "ok");
  CHECK(message([](ApOptions& o) { o.damping = 0.99; }) == "ok");
  CHECK(message([](ApOptions& o) { o.damping = 1.0; }) == "damping must be in [0.5, 1), got 1");
  CHECK(message([](ApOptions& o) { o.damping = 0.4; }) == "damping must be in [0.5, 1), got 0.4");
  CHECK_THAT(message([](ApOptions& o) { o.damping = NAN; }), Contains("damping must be"));
  CHECK_THAT(message([](ApOptions& o) { o.max_iter = 0; }),
             Contains("max_iter must be at least 1"));
  CHECK_THAT(message([](ApOptions& o) { o.convergence_iter = 0; }),
             Contains("convergence_iter must be at least 1"));
  CHECK_THAT(message([](ApOptions& o) { o.threads = 0; }), Contains("threads must be at least 1"));
  CHECK_THAT(message([](ApOptions& o) { o.delta = 0; }), Contains("delta must be finite and > 0"));
  CHECK_THAT(message([](ApOptions& o) { o.preference = INFINITY; }),
             Contains("preference must be finite"));
  const std::vector<float> poses = three_groups(2);
  ApOptions bad;
  bad.damping = 1.5;
  CHECK_THAT(abstract_poses(poses.data(), count(poses), bad).error().message,
             Contains("damping must be in [0.5, 1)"));
}
