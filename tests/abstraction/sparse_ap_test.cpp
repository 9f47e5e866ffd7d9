#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/similarity_graph.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "posetree/eval/cluster_agreement.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::vector<float> fixture_poses() {
  Result<NpyArray<float>> a = read_npy_f32(test::source_path("tests/fixtures/ap_poses.npy"));
  REQUIRE(a.ok());
  return a.value().data;
}

std::vector<float> random_poses(std::int64_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> poses(static_cast<std::size_t>(n * kPoseFloats));
  for (float& v : poses) v = u(rng);
  return poses;
}

std::int64_t count(const std::vector<float>& poses) {
  return static_cast<std::int64_t>(poses.size() / kPoseFloats);
}

}  // namespace

TEST_CASE("adjusted Rand index matches scikit-learn's adjusted_rand_score", "[sparse]") {
  // Values from sklearn.metrics.adjusted_rand_score on the same label lists.
  CHECK(adjusted_rand_index({0, 0, 1, 1, 2, 2, 2}, {5, 5, 5, 1, 1, 2, 2}) == Approx(0.2125));
  CHECK(adjusted_rand_index({0, 0, 1, 1}, {1, 1, 0, 0}) == 1.0);
  CHECK(adjusted_rand_index({0, 1, 2, 3}, {0, 0, 0, 0}) == 0.0);
}

TEST_CASE("the streamed median equals the dense matrix's median", "[sparse]") {
  for (std::int64_t n : {2, 3, 4, 37, 120}) {
    const std::vector<float> poses = random_poses(n, static_cast<unsigned>(n));
    const std::vector<float> s = similarity_matrix(poses.data(), n, 2);
    CHECK(exact_median_similarity(poses.data(), n, 2) == off_diagonal_median(s.data(), n));
  }
  const std::vector<float> poses = fixture_poses();
  const std::vector<float> s = similarity_matrix(poses.data(), count(poses), 2);
  CHECK(exact_median_similarity(poses.data(), count(poses), 3) ==
        off_diagonal_median(s.data(), count(poses)));
}

TEST_CASE("the k-nearest-neighbour graph is symmetric and holds the true neighbours", "[sparse]") {
  const std::int64_t n = 90;
  const int k = 7;
  const std::vector<float> poses = random_poses(n, 5);
  const SimilarityGraph g = knn_similarity_graph(poses.data(), n, k, 2);
  REQUIRE(g.row_begin.size() == static_cast<std::size_t>(n + 1));
  const auto has = [&](std::int64_t i, std::int64_t j) {
    return std::binary_search(g.column.begin() + g.row_begin[i],
                              g.column.begin() + g.row_begin[i + 1], j);
  };
  for (std::int64_t i = 0; i < n; ++i) {
    CHECK(std::is_sorted(g.column.begin() + g.row_begin[i], g.column.begin() + g.row_begin[i + 1]));
    CHECK_FALSE(has(i, i));
    // The brute-force k most similar poses are all there.
    std::vector<std::pair<float, std::int64_t>> row;
    for (std::int64_t j = 0; j < n; ++j) {
      if (j != i) {
        row.emplace_back(-pose_similarity(&poses[i * kPoseFloats], &poses[j * kPoseFloats]), j);
      }
    }
    std::sort(row.begin(), row.end());
    for (int q = 0; q < k; ++q) CHECK(has(i, row[q].second));
    for (std::int64_t e = g.row_begin[i]; e < g.row_begin[i + 1]; ++e) {
      CHECK(has(g.column[e], i));
      CHECK(g.similarity[e] ==
            pose_similarity(&poses[i * kPoseFloats], &poses[g.column[e] * kPoseFloats]));
    }
  }
}

TEST_CASE("sparse AP agrees with dense AP on real poses", "[sparse]") {
  const std::vector<float> poses = fixture_poses();
  const ApResult dense = abstract_poses(poses.data(), count(poses), ApOptions{}).value();
  for (int k : {16, 64, 345}) {
    INFO("k = " << k);
    Result<ApResult> sparse = abstract_poses_sparse(poses.data(), count(poses), k, ApOptions{});
    REQUIRE(sparse.ok());
    CHECK(sparse.value().converged);
    CHECK(sparse.value().preference == dense.preference);
    // scikit-learn itself, with noise seeds 1-4 instead of 0, agrees with seed 0 to ARI
    // 0.971-0.996 here (near-ties); sparse AP (other noise, fewer edges) is as close.
    CHECK(adjusted_rand_index(sparse.value().labels, dense.labels) > 0.97);
    const double k_ratio = static_cast<double>(sparse.value().exemplars.size()) /
                           static_cast<double>(dense.exemplars.size());
    CHECK(std::abs(k_ratio - 1) < 0.02);
    for (std::int64_t e : sparse.value().exemplars) CHECK(sparse.value().labels[e] == e);
  }
}

TEST_CASE("sparse AP: thread counts, degenerate and bad inputs", "[sparse]") {
  const std::vector<float> poses = fixture_poses();
  ApOptions o;
  o.threads = 1;
  const ApResult one = abstract_poses_sparse(poses.data(), count(poses), 16, o).value();
  o.threads = 3;
  CHECK(abstract_poses_sparse(poses.data(), count(poses), 16, o).value().labels == one.labels);

  const ApResult single = abstract_poses_sparse(poses.data(), 1, 8, ApOptions{}).value();
  CHECK(single.labels == std::vector<std::int64_t>{0});
  CHECK_THAT(abstract_poses_sparse(poses.data(), count(poses), 0, ApOptions{}).error().message,
             Contains("k must be at least 1"));
  std::vector<float> bad(poses.begin(), poses.begin() + 4 * kPoseFloats);
  bad[2 * kPoseFloats + 3 * kHead] = INFINITY;
  CHECK_THAT(abstract_poses_sparse(bad.data(), 4, 2, ApOptions{}, "x.npy").error().message,
             Contains("x.npy: frame 2, joint head is not finite"));
  ApOptions wrong;
  wrong.damping = 2;
  CHECK_THAT(abstract_poses_sparse(poses.data(), count(poses), 8, wrong).error().message,
             Contains("damping must be in [0.5, 1)"));
}

TEST_CASE("the vantage-point tree's graph equals the brute-force graph on real poses", "[sparse]") {
  // 01_01 and 01_02 of the bundled sample: 1775 frames of real motion.
  Result<ImportReport> report = import_motions({test::source_path("data/cmu/asf-amc/01/01_01.amc"),
                                                test::source_path("data/cmu/asf-amc/01/01_02.amc")},
                                               ImportOptions{});
  REQUIRE(report.ok());
  std::vector<float> poses = report.value().poses.poses;
  const std::vector<float> fixture = fixture_poses();
  poses.insert(poses.end(), fixture.begin(), fixture.end());
  // Exact copies, so that equal distances must resolve by index as the scan resolves them.
  poses.insert(poses.end(), fixture.begin(), fixture.begin() + 40 * kPoseFloats);
  poses.insert(poses.end(), fixture.begin(), fixture.begin() + 40 * kPoseFloats);
  const std::int64_t n = count(poses);
  INFO("n = " << n);
  REQUIRE(n > 1000);
  for (int k : {1, 8, 64}) {
    INFO("k = " << k);
    const SimilarityGraph tree = knn_similarity_graph(poses.data(), n, k, 2);
    const SimilarityGraph scan = knn_similarity_graph_brute_force(poses.data(), n, k, 2);
    CHECK(tree.row_begin == scan.row_begin);
    CHECK(tree.column == scan.column);
    CHECK(tree.similarity == scan.similarity);
  }
  // Random poses (no structure for the tree to use), all-equal poses, and k beyond n.
  const std::vector<float> noise = random_poses(300, 11);
  CHECK(knn_similarity_graph(noise.data(), 300, 12, 3).column ==
        knn_similarity_graph_brute_force(noise.data(), 300, 12, 1).column);
  std::vector<float> same;
  for (int i = 0; i < 50; ++i)
    same.insert(same.end(), fixture.begin(), fixture.begin() + kPoseFloats);
  CHECK(knn_similarity_graph(same.data(), 50, 5, 2).column ==
        knn_similarity_graph_brute_force(same.data(), 50, 5, 2).column);
  CHECK(knn_similarity_graph(same.data(), 6, 10, 2).column ==
        knn_similarity_graph_brute_force(same.data(), 6, 10, 2).column);
}

TEST_CASE("the sampled median brackets the exact one", "[sparse]") {
  const std::vector<float> poses = fixture_poses();
  const std::int64_t n = count(poses);
  const double exact = exact_median_similarity(poses.data(), n, 2);
  const MedianEstimate full = median_similarity(poses.data(), n, 2);
  CHECK(full.exact);
  CHECK(full.median == exact);
  CHECK(full.pairs == n * (n - 1) / 2);
  const MedianEstimate sampled = median_similarity(poses.data(), n, 2, 1000, 20000);
  CHECK_FALSE(sampled.exact);
  CHECK(sampled.pairs == 20000);
  CHECK(sampled.low <= exact);
  CHECK(exact <= sampled.high);
  CHECK(sampled.low <= sampled.median);
  CHECK(sampled.median <= sampled.high);
  // The same draw for any thread count.
  CHECK(median_similarity(poses.data(), n, 1, 1000, 20000).median == sampled.median);
  // All poses equal: every similarity is -0.
  std::vector<float> same;
  for (int i = 0; i < 30; ++i) same.insert(same.end(), poses.begin(), poses.begin() + kPoseFloats);
  CHECK(exact_median_similarity(same.data(), 30, 2) == 0.0);
}
