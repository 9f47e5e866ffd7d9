#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "posetree/eval/davies_bouldin.h"
#include "posetree/eval/kmeans.h"
#include "posetree/eval/splitting.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::vector<float> fixture_poses() {
  Result<NpyArray<float>> a = read_npy_f32(test::source_path("tests/fixtures/ap_poses.npy"));
  REQUIRE(a.ok());
  return a.value().data;
}

// Points of d = 2 in three groups around x = 0, 5 and 20.
std::vector<float> three_blobs() {
  std::vector<float> x;
  for (float centre : {0.0f, 5.0f, 20.0f}) {
    for (int p = 0; p < 10; ++p) {
      x.push_back(centre + 0.1f * static_cast<float>(p % 3));
      x.push_back(0.1f * static_cast<float>(p % 4));
    }
  }
  return x;
}

}  // namespace

TEST_CASE("Davies-Bouldin index matches scikit-learn's davies_bouldin_score", "[baselines]") {
  const std::vector<float> x = {0, 0, 0, 1, 4, 0, 4, 1, 10, 0, 10, 2, 1, 1};
  // Values from sklearn.metrics.davies_bouldin_score on the same points and labels.
  CHECK(davies_bouldin(x.data(), 7, 2, {0, 0, 1, 1, 2, 2, 0}).value() ==
        Approx(0.2926542963281588).epsilon(1e-12));
  CHECK(davies_bouldin(x.data(), 7, 2, {7, 7, 3, 3, 3, 9, 9}).value() ==
        Approx(4.104654072285013).epsilon(1e-12));
  CHECK_THAT(davies_bouldin(x.data(), 7, 2, {1, 1, 1, 1, 1, 1, 1}).error().message,
             Contains("needs 2 to n - 1 clusters, got 1"));
  CHECK_THAT(davies_bouldin(x.data(), 7, 2, {1, 2}).error().message, Contains("2 labels for 7"));
}

TEST_CASE("KMeans finds separated groups and is deterministic", "[baselines]") {
  const std::vector<float> x = three_blobs();
  const KMeansResult r = kmeans(x.data(), 30, 2, 3, 7).value();
  CHECK(r.converged);
  for (int i = 0; i < 30; ++i) CHECK(r.labels[i] == r.labels[(i / 10) * 10]);
  CHECK(std::set<std::int64_t>(r.labels.begin(), r.labels.end()).size() == 3);

  const std::vector<float> poses = fixture_poses();
  const std::int64_t n = static_cast<std::int64_t>(poses.size() / kPoseFloats);
  const KMeansResult a = kmeans(poses.data(), n, kPoseFloats, 40, 1, 300, 1).value();
  const KMeansResult b = kmeans(poses.data(), n, kPoseFloats, 40, 1, 300, 2).value();
  CHECK(a.labels == b.labels);
  CHECK(a.inertia == b.inertia);
  // More clusters never fit worse by much than fewer: inertia falls with k.
  CHECK(kmeans(poses.data(), n, kPoseFloats, 80, 1).value().inertia < a.inertia);
  CHECK_THAT(kmeans(poses.data(), n, kPoseFloats, 0, 1).error().message,
             Contains("k must be in [1, n = 346], got 0"));
}

TEST_CASE("Splitting reaches the requested k by bisection", "[baselines]") {
  const std::vector<float> poses = fixture_poses();
  const std::int64_t n = static_cast<std::int64_t>(poses.size() / kPoseFloats);
  const SplittingResult wide = split_by_threshold(poses.data(), n, 100.0);
  CHECK(wide.k == 1);
  CHECK(split_by_threshold(poses.data(), n, 0.0).k == n);  // the fixture has no repeated pose
  for (std::int64_t k : {10, 100, 216}) {
    const SplittingResult r = split_to_k(poses.data(), n, k).value();
    CHECK(std::llabs(r.k - k) <= 1);
    // Every frame lies within the threshold of its representative, which represents itself.
    for (std::int64_t i = 0; i < n; ++i) {
      CHECK(r.labels[r.labels[i]] == r.labels[i]);
      CHECK(-pose_similarity(&poses[i * kPoseFloats], &poses[r.labels[i] * kPoseFloats]) <=
            r.threshold);
    }
  }
  CHECK_THAT(split_to_k(poses.data(), n, n + 1).error().message, Contains("k must be in [1, n"));
}
