// Filters (clip tags, mirroring, excluded ranges) on KNN, Region and Recluster: filtered KNN
// returns what a brute-force ranking of the allowed frames returns, over many random filters, k,
// gaps and scopes, on an index with and without KNN's lists and their 8-bit copy.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "filter_fixtures.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/format/index_contents.h"

namespace {

using namespace posetree::test::filters;
using posetree::kCodeDimension;

}  // namespace

TEST_CASE("filtered KNN returns the brute-force ranking of the allowed frames") {
  const posetree::IndexContents c = tagged_library(21);
  const auto n = static_cast<std::int64_t>(c.frame_cluster.size());
  const Index plain = serve(c, false, "filter-plain.ptree");
  const Index lists = serve(c, true, "filter-lists.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(22);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  int compared = 0, selective = 0, empty = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const Filter filter = random_filter(c, rng);
    const std::vector<bool> allowed = allowed_frames(c, filter);
    const auto frame = std::uniform_int_distribution<std::int64_t>(0, n - 1)(rng);
    std::vector<float> q(c.codes.begin() + frame * kCodeDimension,
                         c.codes.begin() + (frame + 1) * kCodeDimension);
    for (float& v : q) v += noise(rng);
    std::vector<pr::FrameRef> motions;
    std::vector<std::int64_t> motion_frames;
    for (int i = 0; i < 300; ++i) {
      const auto clip = std::uniform_int_distribution<std::uint32_t>(0, kTakes - 1)(rng);
      const auto at = std::uniform_int_distribution<std::uint32_t>(
          0, static_cast<std::uint32_t>(c.clips[clip].frame_count) - 1)(rng);
      motions.emplace_back(clip, at);
      motion_frames.push_back(c.clips[clip].first_frame + at);
    }
    std::sort(motion_frames.begin(), motion_frames.end());
    const auto kept = std::count(allowed.begin(), allowed.end(), true);
    selective += kept * 10 < n;
    empty += kept == 0;
    for (const pr::Scope scope : {pr::Scope::Library, pr::Scope::Region, pr::Scope::Motions}) {
      std::vector<std::int64_t> candidates;
      if (scope == pr::Scope::Motions) {
        for (const std::int64_t f : motion_frames)
          if (allowed[f] && (candidates.empty() || candidates.back() != f)) candidates.push_back(f);
      } else {
        for (std::int64_t f = 0; f < n; ++f)
          if (allowed[f] &&
              (scope == pr::Scope::Library || c.frame_cluster[f] == 1 || c.frame_cluster[f] == 2))
            candidates.push_back(f);
      }
      for (const std::uint32_t k : {1u, 10u, 60u}) {
        for (const std::int32_t gap : {0, 1, 45}) {
          const std::vector<std::int64_t> want = brute_force(c, candidates, q, k, gap);
          for (const Index& index : {plain, lists}) {
            const Answer got = knn(*index, q, k, gap, scope, motions, &filter, *ws);
            INFO("trial " << trial << " scope " << static_cast<int>(scope) << " k " << k << " gap "
                          << gap << " lists " << (index == lists) << " allowed " << kept);
            REQUIRE(got.status == pr::StatusCode::Ok);
            REQUIRE(got.frames == want);
            if (scope != pr::Scope::Motions) CHECK(got.candidates == candidates.size());
            for (std::size_t i = 0; i < got.frames.size(); ++i)  // the second half are mirrors
              CHECK(got.mirrored[i] == (got.frames[i] >= c.clips[kTakes / 2].first_frame));
            ++compared;
          }
        }
      }
    }
  }
  CHECK(compared == 150 * 3 * 3 * 3 * 2);
  CHECK(selective > 20);  // the selective filters were drawn, and
  CHECK(empty < 150);     // not every filter kept nothing
}

TEST_CASE("a filter keeping every frame answers as the exact scan, and the 8-bit copy's too") {
  const posetree::IndexContents c = tagged_library(23);
  const Index lists = serve(c, true, "filter-all.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::vector<float> q(c.codes.begin() + 1000 * kCodeDimension,
                             c.codes.begin() + 1001 * kCodeDimension);
  const Filter none;  // empty: no filter, so the lists are probed
  Filter nearly_all;  // every frame but the first: scanned from the 8-bit copy, then refined
  nearly_all.ranges.emplace_back(0u, 0u, 1u);
  const Answer unfiltered = knn(*lists, q, 30, 61, pr::Scope::Library, {}, &none, *ws);
  const Answer filtered = knn(*lists, q, 30, 61, pr::Scope::Library, {}, &nearly_all, *ws);
  REQUIRE(filtered.status == pr::StatusCode::Ok);
  CHECK(unfiltered.candidates < static_cast<std::uint64_t>(c.frame_cluster.size()));  // probed
  CHECK(filtered.candidates == c.frame_cluster.size() - 1);
  CHECK(filtered.frames.front() == 1000);
  CHECK(filtered.distances.front() == 0.0f);
}

TEST_CASE("filters that name what the index lacks are refused naming the field") {
  const posetree::IndexContents c = tagged_library(24);
  const Index index = serve(c, false, "filter-errors.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::vector<float> q(kCodeDimension, 0.0f);
  Filter unknown;
  unknown.include = {"walk", "sprint"};
  Answer a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &unknown, *ws);
  CHECK(a.status == pr::StatusCode::InvalidArgument);
  CHECK(a.message == "knn: filter.include_tags[1] = 'sprint' is not a tag of this index (6 tags)");
  Filter past;
  past.ranges.emplace_back(3u, 10u, 5000u);
  a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &past, *ws);
  CHECK(a.status == pr::StatusCode::OutOfRange);
  CHECK(a.message.find("knn: filter.excluded_ranges[0] = frames 10..5000 of clip 3") == 0);
  Filter no_clip;
  no_clip.ranges.emplace_back(99u, 0u, 1u);
  a = knn(*index, q, 5, 0, pr::Scope::Library, {}, &no_clip, *ws);
  CHECK(a.message == "knn: filter.excluded_ranges[0]: clip 99: the index has 24 clips");
  // The marks a refused filter set are undone: the next request's tags are its own.
  Filter walk;
  walk.include = {"walk"};
  a = knn(*index, q, 500, 0, pr::Scope::Library, {}, &walk, *ws);
  REQUIRE(a.status == pr::StatusCode::Ok);
  const std::vector<bool> allowed = allowed_frames(c, walk);
  for (const std::int64_t f : a.frames) CHECK(allowed[f]);
}
