// KNN's inverted file (section code_lists) against the exact scan on seeded, temporally smooth
// codes: equal answers when every list is probed, high recall and far fewer frames scored when
// only the nearest are, and the `exact` flag always scanning everything.
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/build/code_lists_builder.h"
#include "posetree/build/code_quantizer.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/format/index_contents.h"
#include "served_contents.h"
#include "test_support.h"

namespace {

namespace pr = posetree::protocol;
using posetree::kCodeDimension;

constexpr int kClips = 40;
constexpr int kClipFrames = 500;

// 40 clips of 500 frames: 8 takes whose codes random-walk from a random start, as encoded
// motion does, each in 5 copies with their own noise (a library of takes and their variants).
posetree::IndexContents smooth_contents(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> start(0.0f, 1.0f), step(0.0f, 0.05f), noise(0.0f, 0.03f);
  std::vector<float> takes;
  for (int take = 0; take < kClips / 5; ++take) {
    std::vector<float> z(kCodeDimension);
    for (float& v : z) v = start(rng);
    for (int f = 0; f < kClipFrames; ++f) {
      for (float& v : z) v += step(rng);
      takes.insert(takes.end(), z.begin(), z.end());
    }
  }
  posetree::IndexContents c;
  for (int clip = 0; clip < kClips; ++clip) {
    c.clips.push_back({"clip" + std::to_string(clip), "seeded", std::int64_t{clip} * kClipFrames,
                       kClipFrames, 30.0});
    const std::size_t take = static_cast<std::size_t>(clip % (kClips / 5));
    for (std::size_t i = 0; i < std::size_t{kClipFrames} * kCodeDimension; ++i)
      c.codes.push_back(takes[take * kClipFrames * kCodeDimension + i] + noise(rng));
  }
  posetree::test::add_four_exemplars(c);
  return c;
}

std::shared_ptr<const posetree::daemon::ServedIndex> served_with_lists(posetree::IndexContents c,
                                                                       std::uint32_t min_candidates,
                                                                       const std::string& name,
                                                                       bool quantized = false) {
  posetree::CodeListOptions o;
  o.lists = 100;
  o.nprobe = 4;
  o.min_candidates = min_candidates;
  c.code_lists = posetree::build_code_lists(
      c.codes.data(), static_cast<std::int64_t>(c.frame_cluster.size()), c.clips, o);
  if (quantized)
    c.quantized_codes = posetree::quantize_codes(
        c.codes.data(), static_cast<std::int64_t>(c.frame_cluster.size()), c.code_lists);
  auto loaded = posetree::test::serve_contents(c, name);
  REQUIRE(loaded->view().code_lists() != nullptr);
  REQUIRE((loaded->view().quantized_codes() != nullptr) == quantized);
  return loaded;
}

struct Ranked {
  std::vector<std::int64_t> frames;
  std::vector<float> distances;
  std::uint64_t candidates = 0;
};

// A KNN request by code over the library, or over tree nodes when `region` is not empty.
Ranked rank(const posetree::daemon::ServedIndex& index, const std::vector<float>& code,
            std::uint32_t k, std::int32_t gap, bool exact, const std::vector<int>& region,
            posetree::daemon::Workspace& ws) {
  flatbuffers::FlatBufferBuilder b;
  const auto query = pr::CreateCodeQuery(b, b.CreateVector(code)).Union();
  const auto nodes = region.empty() ? 0 : b.CreateVector(region);
  const auto knn = pr::CreateKnnRequest(b, pr::KnnQuery::CodeQuery, query, k,
                                        region.empty() ? pr::Scope::Library : pr::Scope::Region,
                                        nodes, 0, gap, exact);
  b.Finish(pr::CreateRequest(b, 1, 1, pr::RequestBody::KnnRequest, knn.Union()),
           pr::kRequestIdentifier);
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  const auto handled =
      posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(), limits, stats, ws);
  REQUIRE(handled.status == pr::StatusCode::Ok);
  const auto* r = flatbuffers::GetRoot<pr::Response>(handled.data)->body_as_KnnResponse();
  Ranked a;
  a.candidates = r->candidates();
  for (const pr::Match* m : *r->matches()) {
    a.frames.push_back(std::int64_t{m->clip()} * kClipFrames + m->frame());
    a.distances.push_back(m->distance());
  }
  return a;
}

// A held-out query: a library frame's code moved by noise.
std::vector<float> query_near(const posetree::IndexContents& c, std::mt19937& rng) {
  const auto frame = std::uniform_int_distribution<std::int64_t>(0, kClips * kClipFrames - 1)(rng);
  std::normal_distribution<float> noise(0.0f, 0.1f);
  std::vector<float> q(c.codes.begin() + frame * kCodeDimension,
                       c.codes.begin() + (frame + 1) * kCodeDimension);
  for (float& v : q) v += noise(rng);
  return q;
}

}  // namespace

TEST_CASE("KNN over every list equals the exact scan, gap and k as asked") {
  const posetree::IndexContents c = smooth_contents(7);
  const auto index = served_with_lists(c, kClips * kClipFrames, "lists-all.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(11);
  for (int q = 0; q < 20; ++q) {
    const std::vector<float> code = query_near(c, rng);
    for (const std::uint32_t k : {1u, 30u, 200u}) {
      for (const std::int32_t gap : {0, 61}) {
        const Ranked fast = rank(*index, code, k, gap, false, {}, *ws);
        const Ranked exact = rank(*index, code, k, gap, true, {}, *ws);
        INFO("query " << q << " k " << k << " gap " << gap);
        CHECK(fast.frames == exact.frames);
        CHECK(exact.candidates == kClips * kClipFrames);
      }
    }
  }
}

TEST_CASE("KNN over the nearest lists scores few frames and finds nearly all exact results") {
  const posetree::IndexContents c = smooth_contents(8);
  const auto index = served_with_lists(c, 2000, "lists-some.ptree");
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(12);
  double found = 0, total = 0;
  for (int q = 0; q < 50; ++q) {
    const std::vector<float> code = query_near(c, rng);
    const Ranked fast = rank(*index, code, 30, 61, false, {}, *ws);
    const Ranked exact = rank(*index, code, 30, 61, true, {}, *ws);
    CHECK(fast.candidates >= 2000);
    CHECK(fast.candidates < exact.candidates / 4);
    REQUIRE(fast.frames.size() == 30);
    // Results of one clip stay at least the gap apart on the fast path too.
    for (std::size_t i = 0; i < fast.frames.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (fast.frames[i] / kClipFrames == fast.frames[j] / kClipFrames)
          CHECK(std::llabs(fast.frames[i] - fast.frames[j]) >= 61);
    const std::set<std::int64_t> truth(exact.frames.begin(), exact.frames.end());
    for (const std::int64_t f : fast.frames) found += truth.count(f);
    total += static_cast<double>(exact.frames.size());
  }
  INFO("recall@30 with min_gap " << found / total);
  CHECK(found / total >= 0.95);
}

TEST_CASE("KNN from the codes' 8-bit copy answers exactly what the float codes answer") {
  const posetree::IndexContents c = smooth_contents(9);
  const auto plain = served_with_lists(c, 2000, "lists-float.ptree");
  const auto quantized = served_with_lists(c, 2000, "lists-q8.ptree", true);
  const float bound = quantized->view().quantized_codes()->error_bound;
  INFO("error bound " << bound);
  // Never more than every value half a step off at once.
  const float* step = quantized->view().quantized_codes()->step;
  double worst = 0;
  for (int d = 0; d < kCodeDimension; ++d) worst += 0.25 * step[d] * step[d];
  CHECK(bound > 0.0f);
  CHECK(bound <= std::sqrt(worst) * 1.0001 + 1e-6);
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(13);
  int compared = 0;
  for (int q = 0; q < 30; ++q) {
    const std::vector<float> code = query_near(c, rng);
    for (const std::uint32_t k : {1u, 30u, 200u}) {
      for (const std::int32_t gap : {0, 1, 61}) {
        for (const bool exact : {false, true}) {
          for (const std::vector<int>& region : {std::vector<int>{}, std::vector<int>{1, 2}}) {
            const Ranked want = rank(*plain, code, k, gap, exact, region, *ws);
            const Ranked got = rank(*quantized, code, k, gap, exact, region, *ws);
            INFO("query " << q << " k " << k << " gap " << gap << " exact " << exact << " region "
                          << region.size());
            REQUIRE(got.frames == want.frames);
            CHECK(got.distances == want.distances);  // the float codes' own distances
            CHECK(got.candidates == want.candidates);
            ++compared;
          }
        }
      }
    }
  }
  CHECK(compared == 30 * 3 * 3 * 2 * 2);
}

TEST_CASE("KNN from the 8-bit copy: more results asked than a region holds still answers exactly") {
  const posetree::IndexContents c = smooth_contents(10);
  const auto plain = served_with_lists(c, 2000, "lists-float-few.ptree");
  const auto quantized = served_with_lists(c, 2000, "lists-q8-few.ptree", true);
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::mt19937 rng(14);
  for (int q = 0; q < 5; ++q) {
    const std::vector<float> code = query_near(c, rng);
    // Leaf 0's frames hold fewer than 500 results 61 apart: the approximate pass cannot fill k.
    const Ranked want = rank(*plain, code, 500, 61, false, {0}, *ws);
    const Ranked got = rank(*quantized, code, 500, 61, false, {0}, *ws);
    CHECK(want.frames.size() < 500);
    CHECK(got.frames == want.frames);
    CHECK(got.distances == want.distances);
  }
}
