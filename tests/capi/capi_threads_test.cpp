// Many threads on one handle, more threads than workspaces: every answer equals the one the same
// query gets alone.
#include <atomic>
#include <thread>
#include <vector>

#include "capi_support.h"

using namespace posetree::capi_test;

namespace {

// KNN of frame (clip, frame), k 10, as a list of (clip, frame) pairs.
std::vector<std::uint32_t> knn(posetree_index* index, std::uint32_t clip, std::uint32_t frame) {
  posetree_match matches[10];
  posetree_knn_request q;
  posetree_knn_request_init(&q);
  q.frame = {clip, frame};
  posetree_knn_result r;
  posetree_knn_result_init(&r);
  r.matches = matches;
  r.match_capacity = 10;
  if (posetree_knn(index, &q, &r) != POSETREE_OK) return {};
  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < r.match_count; ++i) {
    out.push_back(matches[i].clip);
    out.push_back(matches[i].frame);
  }
  return out;
}

// CenterView of exemplar e, its edge counts.
std::vector<std::uint16_t> center(posetree_index* index, std::int32_t e, std::size_t n) {
  std::vector<std::uint16_t> counts(n);
  posetree_center_request q;
  posetree_center_request_init(&q);
  q.exemplar = e;
  posetree_center_result r;
  posetree_center_result_init(&r);
  r.edge_counts = counts.data();
  r.edge_count_capacity = n;
  if (posetree_center_view(index, &q, &r) != POSETREE_OK) return {};
  return counts;
}

}  // namespace

TEST_CASE("concurrent queries on one handle answer as they do alone") {
  Handle h(kTinyIndex, 2);
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  constexpr int kQueries = 24;
  std::vector<std::vector<std::uint32_t>> knn_alone(kQueries);
  std::vector<std::vector<std::uint16_t>> center_alone(kQueries);
  for (int i = 0; i < kQueries; ++i) {
    knn_alone[i] = knn(h.index, i % 2 == 0 ? 2u : 0u, static_cast<std::uint32_t>(i * 3));
    REQUIRE(knn_alone[i].size() == 20);
    center_alone[i] =
        center(h.index, i % static_cast<int>(info.exemplar_count), info.exemplar_count);
    REQUIRE(!center_alone[i].empty());
  }
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&, t] {
      for (int round = 0; round < 20; ++round) {
        const int i = (t * 7 + round) % kQueries;
        if (knn(h.index, i % 2 == 0 ? 2u : 0u, static_cast<std::uint32_t>(i * 3)) != knn_alone[i])
          ++mismatches;
        if (center(h.index, i % static_cast<int>(info.exemplar_count), info.exemplar_count) !=
            center_alone[i])
          ++mismatches;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  CHECK(mismatches.load() == 0);
}
