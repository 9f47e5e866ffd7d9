// The C API's searches (KNN by frame, code and window in every scope, recluster, filters, mirror
// flags) answer what the daemon's handler answers for the same request, on the tiny index
// (daemon/tiny-index builds it).
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "capi_support.h"
#include "posetree/format/index_contents.h"
#include "posetree/format/index_file.h"
#include "served_contents.h"
#include "test_support.h"

using namespace posetree::capi_test;
namespace {

// The handler's matches as the C struct, to compare whole lists.
std::vector<posetree_match> matches_of(const pr::KnnResponse* knn) {
  std::vector<posetree_match> out;
  for (const pr::Match* m : *knn->matches())
    out.push_back(posetree_match{m->clip(), m->frame(), m->distance()});
  return out;
}

bool same(const std::vector<posetree_match>& a, const std::vector<posetree_match>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof a[0]) == 0);
}

}  // namespace

TEST_CASE("KNN by frame, code and window, in every scope, equals the handler's") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  posetree_tree tree;
  posetree_tree_init(&tree);
  REQUIRE(posetree_get_tree(h.index, nullptr, &tree) == POSETREE_OK);
  std::vector<posetree_match> matches(30);
  std::vector<float> code(128);
  posetree_knn_result r = knn_result_into(matches);
  r.query_code = code.data();
  r.query_code_capacity = code.size();

  posetree_knn_request q;
  posetree_knn_request_init(&q);
  q.frame = {2, 40};
  q.k = 30;
  q.min_gap = 5;
  REQUIRE(posetree_knn(h.index, &q, &r) == POSETREE_OK);
  const auto* by_frame = ref.ask(pr::RequestBody::KnnRequest,
                                 [&](fb::FlatBufferBuilder& b) {
                                   const pr::FrameRef f(2, 40);
                                   return pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery,
                                                               pr::CreateFrameQuery(b, &f).Union(),
                                                               30, pr::Scope::Library, 0, 0, 5)
                                       .Union();
                                 })
                             .body_as_KnnResponse();
  REQUIRE(r.match_count == 30);
  matches.resize(r.match_count);
  CHECK(same(matches, matches_of(by_frame)));
  CHECK(r.candidates == by_frame->candidates());
  CHECK(matches[0].clip == 2);
  CHECK(matches[0].frame == 40);
  REQUIRE(r.query_code_count == 128);

  // The frame's own code as a code query ranks the same frames, in a region scope.
  posetree_knn_request_init(&q);
  q.query = POSETREE_KNN_CODE;
  q.code = code.data();
  q.code_count = code.size();
  q.k = 10;
  q.scope = POSETREE_SCOPE_REGION;
  q.region_nodes = &tree.root;
  q.region_node_count = 1;
  matches.assign(30, {});
  r.matches = matches.data();
  r.query_code = nullptr;
  REQUIRE(posetree_knn(h.index, &q, &r) == POSETREE_OK);
  const auto* by_code = ref.ask(pr::RequestBody::KnnRequest,
                                [&](fb::FlatBufferBuilder& b) {
                                  const auto c =
                                      pr::CreateCodeQuery(b, b.CreateVector(code)).Union();
                                  const auto nodes = b.CreateVector(&tree.root, 1);
                                  return pr::CreateKnnRequest(b, pr::KnnQuery::CodeQuery, c, 10,
                                                              pr::Scope::Region, nodes)
                                      .Union();
                                })
                            .body_as_KnnResponse();
  matches.resize(r.match_count);
  CHECK(same(matches, matches_of(by_code)));
  CHECK(matches[0].frame == 40);

  // A raw window cut from the index (through Clip), over a set of motions.
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  std::vector<float> window(info.window_frames * 48);
  posetree_clip_request cq;
  posetree_clip_request_init(&cq);
  cq.clip = 2;
  cq.start = 10;
  cq.count = info.window_frames;
  posetree_positions_result pr_;
  posetree_positions_result_init(&pr_);
  pr_.positions = window.data();
  pr_.position_capacity = window.size();
  REQUIRE(posetree_clip(h.index, &cq, &pr_) == POSETREE_OK);
  const posetree_frame_ref motions[3] = {{0, 5}, {2, 40}, {2, 9}};
  posetree_knn_request_init(&q);
  q.query = POSETREE_KNN_WINDOW;
  q.window = window.data();
  q.window_frames = info.window_frames;
  q.scope = POSETREE_SCOPE_MOTIONS;
  q.motions = motions;
  q.motion_count = 3;
  q.min_gap = 0;  // frames 9 and 40 of clip 2 both, though within one window
  matches.assign(30, {});
  r.matches = matches.data();
  REQUIRE(posetree_knn(h.index, &q, &r) == POSETREE_OK);
  const auto* by_window =
      ref.ask(pr::RequestBody::KnnRequest,
              [&](fb::FlatBufferBuilder& b) {
                const auto w = pr::CreateWindowQuery(b, b.CreateVector(window), 30);
                const pr::FrameRef m[3] = {{0, 5}, {2, 40}, {2, 9}};
                return pr::CreateKnnRequest(b, pr::KnnQuery::WindowQuery, w.Union(), 10,
                                            pr::Scope::Motions, 0, b.CreateVectorOfStructs(m, 3), 0)
                    .Union();
              })
          .body_as_KnnResponse();
  matches.resize(r.match_count);
  CHECK(r.match_count == 3);
  CHECK(same(matches, matches_of(by_window)));
}

TEST_CASE("recluster equals the handler's") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  std::vector<posetree_frame_ref> motions;
  for (std::uint32_t f = 0; f < 60; f += 3) motions.push_back({f % 2 == 0 ? 2u : 0u, f});
  posetree_recluster_request q;
  posetree_recluster_request_init(&q);
  q.motions = motions.data();
  q.motion_count = motions.size();
  q.damping = 0.7;
  std::vector<posetree_frame_ref> out(motions.size());
  std::vector<std::uint32_t> labels(motions.size()), exemplars(motions.size());
  posetree_recluster_result r;
  posetree_recluster_result_init(&r);
  r.motions = out.data();
  r.labels = labels.data();
  r.motion_capacity = out.size();
  r.cluster_exemplars = exemplars.data();
  r.cluster_capacity = exemplars.size();
  REQUIRE(posetree_recluster(h.index, &q, &r) == POSETREE_OK);
  const auto* expected =
      ref.ask(pr::RequestBody::ReclusterRequest,
              [&](fb::FlatBufferBuilder& b) {
                std::vector<pr::FrameRef> m;
                for (const auto& x : motions) m.emplace_back(x.clip, x.frame);
                return pr::CreateReclusterRequest(b, b.CreateVectorOfStructs(m), 0, 1, 1.0,
                                                  flatbuffers::nullopt, 0.7)
                    .Union();
              })
          .body_as_ReclusterResponse();
  REQUIRE(r.motion_count == motions.size());
  CHECK(r.iterations == expected->iterations());
  CHECK(r.preference == expected->preference());
  CHECK(std::vector<std::uint32_t>(expected->labels()->begin(), expected->labels()->end()) ==
        labels);
  REQUIRE(r.cluster_count == expected->clusters()->size());
  REQUIRE(r.cluster_count >= 1);
  for (std::size_t c = 0; c < r.cluster_count; ++c)
    CHECK(exemplars[c] == expected->clusters()->Get(static_cast<fb::uoffset_t>(c))->exemplar());
}

TEST_CASE("a filter passes through: KNN and Region without the excluded frames, as the handler's") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  posetree_tree tree;
  posetree_tree_init(&tree);
  REQUIRE(posetree_get_tree(h.index, nullptr, &tree) == POSETREE_OK);
  const posetree_frame_range ranges[2] = {{2, 0, 60}, {0, 0, 20}};  // clip 2's frame 40 is out
  posetree_filter filter;
  posetree_filter_init(&filter);
  filter.excluded_ranges = ranges;
  filter.excluded_range_count = 2;
  std::vector<posetree_match> matches;
  posetree_knn_result r;
  // KNN of frame 40 of clip 2 under `filter`, its matches into `matches`.
  const auto knn_under_filter = [&] {
    matches.assign(30, {});
    r = knn_result_into(matches);
    posetree_knn_request q;
    posetree_knn_request_init(&q);
    q.frame = {2, 40};
    q.k = 30;
    q.filter = &filter;
    return posetree_knn(h.index, &q, &r);
  };
  REQUIRE(knn_under_filter() == POSETREE_OK);
  const auto* filtered =
      ref.ask(pr::RequestBody::KnnRequest,
              [&](fb::FlatBufferBuilder& b) {
                const pr::FrameRef f(2, 40);
                const pr::FrameRange out[2] = {{2, 0, 60}, {0, 0, 20}};
                const auto allowed = pr::CreateFilter(b, 0, 0, b.CreateVectorOfStructs(out, 2));
                return pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery,
                                            pr::CreateFrameQuery(b, &f).Union(), 30,
                                            pr::Scope::Library, 0, 0, -1, false, nullptr, allowed)
                    .Union();
              })
          .body_as_KnnResponse();
  matches.resize(r.match_count);
  CHECK(same(matches, matches_of(filtered)));
  for (const posetree_match& m : matches) {
    CHECK_FALSE((m.clip == 2 && m.frame < 60));
    CHECK_FALSE((m.clip == 0 && m.frame < 20));
  }
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  CHECK(r.candidates == info.frame_count - 80);

  // Region: the excluded frames are cut out of its segments.
  posetree_region_request rq;
  posetree_region_request_init(&rq);
  rq.nodes = &tree.root;
  rq.node_count = 1;
  rq.filter = &filter;
  std::vector<posetree_segment> segments(10000);
  posetree_region_result rr;
  posetree_region_result_init(&rr);
  rr.segments = segments.data();
  rr.segment_capacity = segments.size();
  std::vector<int32_t> exemplars(info.exemplar_count);
  rr.exemplars = exemplars.data();
  rr.exemplar_capacity = exemplars.size();
  REQUIRE(posetree_region(h.index, &rq, &rr) == POSETREE_OK);
  CHECK(rr.total_frames == info.frame_count - 80);

  // A tag this index lacks (it has none) is refused, naming it.
  const char* tags[1] = {"walk"};
  filter.include_tags = tags;
  filter.include_tag_count = 1;
  CHECK(knn_under_filter() == POSETREE_INVALID_ARGUMENT);
  CHECK(std::string(posetree_last_message()) ==
        "knn: filter.include_tags[0] = 'walk' is not a tag of this index (0 tags)");
  CHECK(info.tag_count == 0);
}

TEST_CASE("KNN flags each match that is a mirror, as Clip info does") {
  // Four takes of random-walk codes, the last two flagged as the first two's mirrors.
  posetree::IndexContents c;
  std::mt19937 rng(17);
  std::normal_distribution<float> step(0.0f, 0.05f);
  std::vector<float> z(posetree::kCodeDimension, 0.0f);
  for (int t = 0; t < 4; ++t) {
    c.clips.push_back({"take" + std::to_string(t), "seeded", 200 * t, 200, 30.0});
    c.clip_mirrors.counterpart.push_back((t + 2) % 4);
    c.clip_mirrors.mirrored.push_back(t >= 2 ? 1 : 0);
    for (int f = 0; f < 200; ++f) {
      for (float& v : z) v += step(rng);
      c.codes.insert(c.codes.end(), z.begin(), z.end());
    }
  }
  posetree::test::add_four_exemplars(c);
  const std::string path = posetree::test::write_temp_file("capi-mirrors.ptree", "");
  auto sections = posetree::encode_contents(c);
  REQUIRE(sections.ok());
  REQUIRE(posetree::write_index_file(path, sections.value()).ok());

  Handle h(path.c_str());
  std::vector<posetree_match> matches(12);
  std::vector<std::uint8_t> mirrored(12, 7);  // 7: never written
  posetree_knn_result r = knn_result_into(matches);
  r.mirrored = mirrored.data();
  posetree_knn_request q;
  posetree_knn_request_init(&q);
  q.frame = {1, 199};  // the walk goes on into take 2, the first mirror: both sides match
  q.k = 12;
  q.min_gap = 10;
  REQUIRE(posetree_knn(h.index, &q, &r) == POSETREE_OK);
  REQUIRE(r.match_count == 12);
  int mirrors = 0;
  for (std::size_t i = 0; i < r.match_count; ++i) {
    posetree_clip_info clip;
    posetree_clip_info_init(&clip);
    REQUIRE(posetree_get_clip_info(h.index, matches[i].clip, &clip) == POSETREE_OK);
    CHECK(mirrored[i] == clip.mirrored);
    CHECK(mirrored[i] == (matches[i].clip >= 2 ? 1 : 0));
    mirrors += mirrored[i];
  }
  CHECK(mirrors > 0);
  CHECK(mirrors < 12);

  // Without mirrors in the index every flag is 0; without an array nothing is written.
  Handle tiny(kTinyIndex);
  std::fill(mirrored.begin(), mirrored.end(), 7);
  r = knn_result_into(matches);
  r.mirrored = mirrored.data();
  q.frame = {2, 40};
  REQUIRE(posetree_knn(tiny.index, &q, &r) == POSETREE_OK);
  for (std::size_t i = 0; i < 12; ++i) CHECK(mirrored[i] == (i < r.match_count ? 0 : 7));
}
