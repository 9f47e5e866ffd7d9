#include <catch2/catch.hpp>

#include <unistd.h>
#include <filesystem>

#include "posetree/abstraction/similarity_graph.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/core/skeleton16.h"
#include "test_support.h"
#include "thread_ranks.h"

using namespace posetree;

namespace {

std::vector<float> fixture_poses() {
  Result<NpyArray<float>> a = read_npy_f32(test::source_path("tests/fixtures/ap_poses.npy"));
  REQUIRE(a.ok());
  return a.value().data;
}

// Each rank's result of abstract_poses_sparse over `ranks` thread ranks.
std::vector<ApResult> over_ranks(const std::vector<float>& poses, int ranks, int k, ApOptions o) {
  std::vector<Result<ApResult>> got(static_cast<std::size_t>(ranks), Error{"not run"});
  test::ThreadRanks all(ranks);
  all.run([&](RankExchange& ex) {
    ApOptions mine = o;
    mine.exchange = &ex;
    mine.threads = 1;
    got[ex.rank()] = abstract_poses_sparse(
        poses.data(), static_cast<std::int64_t>(poses.size() / kPoseFloats), k, mine);
  });
  std::vector<ApResult> out;
  for (Result<ApResult>& r : got) {
    REQUIRE(r.ok());
    out.push_back(std::move(r.value()));
  }
  return out;
}

}  // namespace

TEST_CASE("row shards: even splits, moved to clip starts, empty ranks allowed", "[sparse][ranks]") {
  CHECK(row_shards(10, 1).bounds == std::vector<std::int64_t>{0, 10});
  CHECK(row_shards(10, 3).bounds == std::vector<std::int64_t>{0, 3, 6, 10});
  CHECK(row_shards(10, 3, {0, 4, 9}).bounds == std::vector<std::int64_t>{0, 4, 4, 10});
  CHECK(row_shards(100, 2, {0, 40, 70}).bounds == std::vector<std::int64_t>{0, 40, 100});
  const RowShards s = row_shards(10, 3);
  CHECK(s.owner(0) == 0);
  CHECK(s.owner(5) == 1);
  CHECK(s.owner(9) == 2);
}

TEST_CASE("the neighbour graph built over ranks is the one-process graph, row for row",
          "[sparse][ranks]") {
  const std::vector<float> poses = fixture_poses();
  const auto n = static_cast<std::int64_t>(poses.size() / kPoseFloats);
  const SimilarityGraph whole = knn_similarity_graph(poses.data(), n, 8, 2);
  for (int ranks : {2, 3, 5}) {
    INFO(ranks << " ranks");
    std::vector<SimilarityGraph> parts(static_cast<std::size_t>(ranks));
    test::ThreadRanks all(ranks);
    all.run([&](RankExchange& ex) {
      parts[ex.rank()] =
          knn_similarity_graph_shard(poses.data(), n, 8, 1, row_shards(n, ranks), ex);
    });
    std::vector<std::int64_t> column;
    std::vector<float> similarity;
    for (const SimilarityGraph& g : parts) {
      column.insert(column.end(), g.column.begin(), g.column.end());
      similarity.insert(similarity.end(), g.similarity.begin(), g.similarity.end());
      for (std::int64_t r = 0; r < g.rows(); ++r) {
        const std::int64_t i = g.first_row + r;
        CHECK(g.row_begin[r + 1] - g.row_begin[r] == whole.row_begin[i + 1] - whole.row_begin[i]);
      }
    }
    CHECK(column == whole.column);
    CHECK(similarity == whole.similarity);
    CHECK(parts[1].pairs_sent > 0);
  }
}

TEST_CASE("sparse AP over ranks gives one process's labels, at every rank count",
          "[sparse][ranks]") {
  const std::vector<float> poses = fixture_poses();
  const auto n = static_cast<std::int64_t>(poses.size() / kPoseFloats);
  const ApResult one = abstract_poses_sparse(poses.data(), n, 16, ApOptions{}).value();
  REQUIRE(one.exemplars.size() > 10);
  // Clip starts that leave rank 1 of 4 empty: a rank without rows still takes part.
  for (int ranks : {2, 3, 4}) {
    INFO(ranks << " ranks");
    ApOptions o;
    if (ranks == 4) o.clip_starts = {0, 100, 250};  // bounds 0, 100, 100, 250, 346
    const std::vector<ApResult> r = over_ranks(poses, ranks, 16, o);
    for (const ApResult& each : r) {
      CHECK(each.labels == one.labels);
      CHECK(each.iterations == one.iterations);
    }
    const ApShards& s = r[0].shards;
    CHECK(s.ranks == ranks);
    std::int64_t edges = 0;
    for (std::int64_t e : s.edges) edges += e;
    CHECK(edges == one.shards.edges[0]);
    CHECK(s.r_sent[0] > 0);
  }
}

TEST_CASE("a checkpointed run resumed from its last checkpoint ends with the same labels",
          "[sparse][ranks]") {
  const std::vector<float> poses = fixture_poses();
  const auto n = static_cast<std::int64_t>(poses.size() / kPoseFloats);
  const ApResult one = abstract_poses_sparse(poses.data(), n, 16, ApOptions{}).value();
  REQUIRE(one.iterations > 12);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("posetree-ckpt-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ApOptions o;
  o.checkpoint_dir = dir.string();
  o.checkpoint_every = 4;
  o.max_iter = 10;  // a run cut short: its last checkpoint is after iteration 8
  over_ranks(poses, 3, 16, o);
  o.max_iter = 200;
  const std::vector<ApResult> resumed = over_ranks(poses, 3, 16, o);
  CHECK(resumed[0].shards.resumed_from == 8);
  CHECK(resumed[0].labels == one.labels);
  CHECK(resumed[0].iterations == one.iterations);
  // Over another rank count the checkpoint does not apply: a fresh start, the same labels.
  const std::vector<ApResult> two = over_ranks(poses, 2, 16, o);
  CHECK(two[0].shards.resumed_from == 0);
  CHECK(two[0].labels == one.labels);
  std::filesystem::remove_all(dir);
  o.checkpoint_every = 0;
  CHECK_THAT(abstract_poses_sparse(poses.data(), n, 16, o).error().message,
             Catch::Matchers::Contains("checkpoint_every must be at least 1"));
}
