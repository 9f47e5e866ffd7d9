// posetree_service without a daemon process: request costs, and the KNN handler against a
// brute-force ranking over the tiny index (the daemon/tiny-index fixture builds it).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/client/client.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/daemon/served_index.h"
#include "posetree/format/index_contents.h"

namespace {

namespace pr = posetree::protocol;
using posetree::IndexView;
using posetree::MappedIndex;
using posetree::client::Reply;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

struct Direct {
  MappedIndex mapped;
  IndexView view;
};

Direct open_direct(const std::string& path) {
  auto mapped = MappedIndex::open(path, true);
  REQUIRE(mapped.ok());
  auto view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  return Direct{std::move(mapped.value()), std::move(view.value())};
}

float code_distance(const IndexView& v, std::int64_t a, std::int64_t b) {
  double s = 0;
  for (int i = 0; i < posetree::kCodeDimension; ++i) {
    const double d = v.code(a)[i] - v.code(b)[i];
    s += d * d;
  }
  return static_cast<float>(std::sqrt(s));
}

std::int32_t clip_of(const IndexView& v, std::int64_t frame) {
  for (std::size_t c = 0; c < v.clips().size(); ++c) {
    if (frame < v.clips()[c].first_frame + v.clips()[c].frame_count)
      return static_cast<std::int32_t>(c);
  }
  return -1;
}

}  // namespace

TEST_CASE("requests are costed: KNN in milliseconds, Recluster and long lists unbounded") {
  using posetree::daemon::RequestCost;
  const posetree::daemon::Limits limits;
  const auto cost = [&](pr::RequestBody type, flatbuffers::Offset<void> body,
                        flatbuffers::FlatBufferBuilder& b) {
    b.Finish(pr::CreateRequest(b, 1, 1, type, body), pr::kRequestIdentifier);
    return posetree::daemon::request_cost(b.GetBufferPointer(), b.GetSize(), limits);
  };
  flatbuffers::FlatBufferBuilder b;
  CHECK(cost(pr::RequestBody::InfoRequest, pr::CreateInfoRequest(b).Union(), b) ==
        RequestCost::kMicroseconds);
  b.Clear();
  CHECK(cost(pr::RequestBody::TreeRequest, pr::CreateTreeRequest(b).Union(), b) ==
        RequestCost::kMicroseconds);
  b.Clear();
  CHECK(cost(pr::RequestBody::CenterViewRequest, pr::CreateCenterViewRequest(b, 3).Union(), b) ==
        RequestCost::kMicroseconds);
  b.Clear();
  const pr::FrameRef ref(0, 1);
  const auto knn =
      pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, pr::CreateFrameQuery(b, &ref).Union(), 5);
  CHECK(cost(pr::RequestBody::KnnRequest, knn.Union(), b) == RequestCost::kMilliseconds);
  b.Clear();
  CHECK(cost(pr::RequestBody::ReclusterRequest, pr::CreateReclusterRequest(b).Union(), b) ==
        RequestCost::kUnbounded);
  b.Clear();
  // A long list of poses is unbounded too; garbage and oversized bytes get a quick error.
  std::vector<pr::FrameRef> many(20000, ref);
  const auto poses = pr::CreatePosesRequest(b, b.CreateVectorOfStructs(many));
  CHECK(cost(pr::RequestBody::PosesRequest, poses.Union(), b) == RequestCost::kUnbounded);
  const std::vector<std::uint8_t> garbage(100, 0xAB);
  CHECK(posetree::daemon::request_cost(garbage.data(), garbage.size(), limits) ==
        RequestCost::kMicroseconds);
  const std::vector<std::uint8_t> oversized(limits.max_message_bytes + 1, 0xAB);
  CHECK(posetree::daemon::request_cost(oversized.data(), oversized.size(), limits) ==
        RequestCost::kMicroseconds);
}

// The greedy KNN answer by brute force over `candidates` (library frames, repeats allowed):
// nearest first (double distances), a frame skipped when a result of its clip is closer than
// `apart_by` frames.
static std::vector<std::int64_t> brute_force_knn(const IndexView& v, std::int64_t query,
                                                 std::vector<std::int64_t> candidates,
                                                 std::size_t k, std::int64_t apart_by,
                                                 std::vector<float>& distance) {
  distance.assign(static_cast<std::size_t>(v.frame_count()), 0.0f);
  for (std::int64_t f = 0; f < v.frame_count(); ++f) distance[f] = code_distance(v, query, f);
  std::stable_sort(candidates.begin(), candidates.end(),
                   [&](auto a, auto b) { return distance[a] < distance[b]; });
  std::vector<std::int64_t> picked;
  for (const std::int64_t f : candidates) {
    bool apart = true;
    for (const std::int64_t p : picked)
      if (clip_of(v, p) == clip_of(v, f) && std::llabs(p - f) < apart_by) apart = false;
    if (apart) picked.push_back(f);
    if (picked.size() == k) break;
  }
  return picked;
}

TEST_CASE("KNN selection equals brute force over many queries, k, gaps and scopes") {
  const Direct d = open_direct(kTinyIndex);
  auto served = posetree::daemon::ServedIndex::load(kTinyIndex);
  REQUIRE(served.ok());
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::int64_t n = d.view.frame_count();
  std::vector<std::int64_t> library(static_cast<std::size_t>(n));
  for (std::int64_t f = 0; f < n; ++f) library[f] = f;
  // A list of motions with repeats: every 7th frame, and frames 100-119 twice.
  std::vector<std::int64_t> listed;
  for (std::int64_t f = 0; f < n; f += 7) listed.push_back(f);
  for (std::int64_t f = 100; f < 120; ++f) listed.insert(listed.end(), {f, f});
  int compared = 0;
  for (const std::int64_t query : {std::int64_t{0}, n / 3, n / 2, n - 1}) {
    for (const std::uint32_t k : {1u, 5u, 30u, 200u}) {
      for (const std::int32_t gap : {-1, 0, 10, 1000000}) {
        for (const bool use_list : {false, true}) {
          const std::int64_t apart_by = std::max<std::int64_t>(gap < 0 ? 61 : gap, 1);
          std::vector<float> distance;
          const std::vector<std::int64_t> expected =
              brute_force_knn(d.view, query, use_list ? listed : library, k, apart_by, distance);
          flatbuffers::FlatBufferBuilder b;
          const std::int32_t clip = clip_of(d.view, query);
          const pr::FrameRef ref(
              static_cast<std::uint32_t>(clip),
              static_cast<std::uint32_t>(query - d.view.clips()[clip].first_frame));
          std::vector<pr::FrameRef> refs;
          for (const std::int64_t f : listed) {
            const std::int32_t c = clip_of(d.view, f);
            refs.emplace_back(c, static_cast<std::uint32_t>(f - d.view.clips()[c].first_frame));
          }
          const auto motions = use_list ? b.CreateVectorOfStructs(refs) : 0;
          const auto knn = pr::CreateKnnRequest(
              b, pr::KnnQuery::FrameQuery, pr::CreateFrameQuery(b, &ref).Union(), k,
              use_list ? pr::Scope::Motions : pr::Scope::Library, 0, motions, gap);
          b.Finish(pr::CreateRequest(b, 9, 1, pr::RequestBody::KnnRequest, knn.Union()),
                   pr::kRequestIdentifier);
          const auto handled = posetree::daemon::handle_request(
              *served.value(), b.GetBufferPointer(), b.GetSize(), limits, stats, *ws);
          const Reply reply = Reply::from_bytes(
              std::vector<std::uint8_t>(handled.data, handled.data + handled.size));
          INFO("query " << query << " k " << k << " gap " << gap << " list " << use_list);
          REQUIRE(reply.ok());
          const auto* matches = reply.body<pr::KnnResponse>()->matches();
          REQUIRE(matches->size() == expected.size());
          for (std::size_t m = 0; m < expected.size(); ++m) {
            const pr::Match* match = matches->Get(static_cast<flatbuffers::uoffset_t>(m));
            const std::int64_t frame = d.view.clips()[match->clip()].first_frame + match->frame();
            CHECK(match->distance() == Approx(distance[expected[m]]).margin(1e-4));
            // Frames must agree wherever the order is not decided by a near tie.
            const bool near_tie = std::abs(distance[frame] - distance[expected[m]]) < 1e-4f;
            if (!near_tie) CHECK(frame == expected[m]);
          }
          ++compared;
        }
      }
    }
  }
  CHECK(compared == 128);
}

// CenterView's edge counts, computed per request from the tree, on every pair of exemplars of
// `path`: against a plain breadth-first search of the tree and, in a version-1 file, against the
// stored K x K matrix. Returns the pairs compared.
static std::int64_t check_center_views(const std::string& path, bool version1) {
  const Direct d = open_direct(path);
  auto served = posetree::daemon::ServedIndex::load(path);
  REQUIRE(served.ok());
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  const std::string_view matrix = d.mapped.section(posetree::SectionType::kTreeDistances);
  const std::int64_t k = d.view.exemplar_count();
  CHECK(matrix.size() == (version1 ? static_cast<std::size_t>(2 * k * k) : 0));
  std::int64_t pairs = 0, wrong_bfs = 0, wrong_matrix = 0, wrong_max = 0;
  for (std::int32_t e = 0; e < k; ++e) {
    flatbuffers::FlatBufferBuilder b;
    b.Finish(pr::CreateRequest(b, 3, 1, pr::RequestBody::CenterViewRequest,
                               pr::CreateCenterViewRequest(b, e).Union()),
             pr::kRequestIdentifier);
    const auto handled = posetree::daemon::handle_request(*served.value(), b.GetBufferPointer(),
                                                          b.GetSize(), limits, stats, *ws);
    const Reply reply =
        Reply::from_bytes(std::vector<std::uint8_t>(handled.data, handled.data + handled.size));
    REQUIRE(reply.ok());
    const auto* center = reply.body<pr::CenterViewResponse>();
    REQUIRE(center->edge_counts()->size() == static_cast<std::uint32_t>(k));
    const std::vector<int> bfs = d.view.tree().edge_counts_from(e);
    int furthest = 0;
    for (std::int32_t o = 0; o < k; ++o) {
      const int got = center->edge_counts()->Get(static_cast<flatbuffers::uoffset_t>(o));
      wrong_bfs += got != bfs[o];
      furthest = std::max(furthest, bfs[o]);
      if (version1) {
        std::uint16_t stored = 0;
        std::memcpy(&stored, matrix.data() + 2 * (e * k + o), 2);
        wrong_matrix += got != stored;
      }
      ++pairs;
    }
    wrong_max += center->max_edge_count() != furthest;
  }
  CHECK(wrong_bfs == 0);
  CHECK(wrong_matrix == 0);
  CHECK(wrong_max == 0);
  return pairs;
}

TEST_CASE("CenterView equals a breadth-first search on every pair, and the v1 golden's matrix") {
  const std::int64_t tiny = check_center_views(kTinyIndex, false);
  CHECK(tiny > 100 * 100);
  CHECK(check_center_views(POSETREE_SOURCE_DIR "/tests/fixtures/golden-v1.ptree", true) == 400);
}

TEST_CASE("Tree replies are built once a load and carry each request's id") {
  namespace fb = flatbuffers;
  auto tiny = posetree::daemon::ServedIndex::load(kTinyIndex);
  auto golden =
      posetree::daemon::ServedIndex::load(POSETREE_SOURCE_DIR "/tests/fixtures/golden-v2.ptree");
  REQUIRE(tiny.ok());
  REQUIRE(golden.ok());
  posetree::daemon::Workspace ws;
  posetree::daemon::RequestStats stats;
  const auto tree = [&](const posetree::daemon::ServedIndex& index, std::uint64_t id) {
    fb::FlatBufferBuilder b;
    b.Finish(
        pr::CreateRequest(b, id, 1, pr::RequestBody::TreeRequest, pr::CreateTreeRequest(b).Union()),
        pr::kRequestIdentifier);
    const auto handled = posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(),
                                                          posetree::daemon::Limits{}, stats, ws);
    fb::Verifier verifier(handled.data, handled.size);
    REQUIRE(verifier.VerifyBuffer<pr::Response>(pr::kResponseIdentifier));
    return std::vector<std::uint8_t>(handled.data, handled.data + handled.size);
  };
  const auto first = tree(*tiny.value(), 5);
  const auto second = tree(*tiny.value(), 9);
  const auto zero = tree(*tiny.value(), 0);
  const auto* r5 = fb::GetRoot<pr::Response>(first.data());
  const auto* r9 = fb::GetRoot<pr::Response>(second.data());
  CHECK(r5->id() == 5);
  CHECK(r9->id() == 9);
  CHECK(fb::GetRoot<pr::Response>(zero.data())->id() == 0);
  CHECK(r9->status() == pr::StatusCode::Ok);
  const auto* t = r9->body_as_TreeResponse();
  REQUIRE(t != nullptr);
  CHECK(t->leaf_count() == static_cast<std::uint32_t>(tiny.value()->exemplar_count()));
  CHECK(t->edges()->size() == static_cast<std::uint32_t>(tiny.value()->view().tree().edges.size()));
  // Only the id differs between the replies.
  REQUIRE(first.size() == second.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < first.size(); ++i) differing += first[i] != second[i];
  CHECK(differing == 1);
  // Another load gets its own tree, not the cached one.
  const auto other = tree(*golden.value(), 3);
  const auto* g = fb::GetRoot<pr::Response>(other.data());
  CHECK(g->id() == 3);
  CHECK(g->body_as_TreeResponse()->leaf_count() == 20);
}
