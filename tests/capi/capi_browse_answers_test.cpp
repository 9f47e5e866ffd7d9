// The C API's browsing calls (info, clips, tree, center view, region, poses, clip) answer what the
// daemon's handler answers for the same request, on the tiny index (daemon/tiny-index builds it).
#include <string>
#include <vector>

#include "capi_support.h"

using namespace posetree::capi_test;

TEST_CASE("info and clips are the handler's Info") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  posetree_info info;
  posetree_info_init(&info);
  REQUIRE(posetree_get_info(h.index, &info) == POSETREE_OK);
  const auto* expected =
      ref.ask(pr::RequestBody::InfoRequest,
              [](fb::FlatBufferBuilder& b) { return pr::CreateInfoRequest(b).Union(); })
          .body_as_InfoResponse();
  CHECK(info.frame_count == expected->frame_count());
  CHECK(info.exemplar_count == expected->exemplar_count());
  CHECK(info.fps == expected->fps());
  CHECK(info.code_dimension == expected->code_dimension());
  CHECK(info.window_frames == expected->window_frames());
  CHECK(std::string(info.build_id) == expected->build_id()->str());
  CHECK(std::string(info.metadata_json) == expected->metadata_json()->str());
  REQUIRE(info.clip_count == expected->clips()->size());
  for (std::uint32_t c = 0; c < info.clip_count; ++c) {
    posetree_clip_info clip;
    posetree_clip_info_init(&clip);
    REQUIRE(posetree_get_clip_info(h.index, c, &clip) == POSETREE_OK);
    CHECK(std::string(clip.name) == expected->clips()->Get(c)->name()->str());
    CHECK(clip.first_frame == expected->clips()->Get(c)->first_frame());
    CHECK(clip.frame_count == expected->clips()->Get(c)->frame_count());
  }
}

TEST_CASE("the tree is the handler's Tree") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  posetree_tree tree;
  posetree_tree_init(&tree);
  REQUIRE(posetree_get_tree(h.index, nullptr, &tree) == POSETREE_OK);
  const auto* expected =
      ref.ask(pr::RequestBody::TreeRequest,
              [](fb::FlatBufferBuilder& b) { return pr::CreateTreeRequest(b).Union(); })
          .body_as_TreeResponse();
  REQUIRE(tree.node_count == expected->node_count());
  REQUIRE(tree.edge_count == expected->edges()->size());
  CHECK(tree.root == expected->root());
  for (std::uint32_t e = 0; e < tree.edge_count; ++e) {
    CHECK(tree.edges[2 * e] == expected->edges()->Get(e)->a());
    CHECK(tree.edges[2 * e + 1] == expected->edges()->Get(e)->b());
  }
  for (std::uint32_t l = 0; l < tree.leaf_count; ++l)
    CHECK(tree.leaf_exemplars[l].frame == expected->leaf_exemplars()->Get(l)->frame());
  for (std::uint32_t n = 0; n < tree.node_count; ++n) {
    CHECK(tree.parent[n] == expected->parent()->Get(n));
    CHECK(tree.layout[2 * n] == expected->layout()->Get(n)->x());
  }
  // A request struct with no field set asks for the same whole tree, the same arrays.
  posetree_tree_request which;
  posetree_tree_request_init(&which);
  posetree_tree again;
  posetree_tree_init(&again);
  REQUIRE(posetree_get_tree(h.index, &which, &again) == POSETREE_OK);
  CHECK(again.edges == tree.edges);
  CHECK(again.node_count == tree.node_count);
}

TEST_CASE("center view, region, poses and clip equal the handler's") {
  Handle h(kTinyIndex);
  Reference ref(kTinyIndex);
  posetree_tree tree;
  posetree_tree_init(&tree);
  REQUIRE(posetree_get_tree(h.index, nullptr, &tree) == POSETREE_OK);
  for (std::int32_t e : {0, static_cast<std::int32_t>(tree.leaf_count) - 1}) {
    std::vector<std::uint16_t> counts(tree.leaf_count);
    posetree_center_request q;
    posetree_center_request_init(&q);
    q.exemplar = e;
    posetree_center_result r;
    posetree_center_result_init(&r);
    r.edge_counts = counts.data();
    r.edge_count_capacity = counts.size();
    REQUIRE(posetree_center_view(h.index, &q, &r) == POSETREE_OK);
    const auto* expected =
        ref.ask(pr::RequestBody::CenterViewRequest,
                [&](fb::FlatBufferBuilder& b) { return pr::CreateCenterViewRequest(b, e).Union(); })
            .body_as_CenterViewResponse();
    CHECK(r.max_edge_count == expected->max_edge_count());
    REQUIRE(r.edge_count_count == expected->edge_counts()->size());
    CHECK(std::vector<std::uint16_t>(expected->edge_counts()->begin(),
                                     expected->edge_counts()->end()) == counts);
    CHECK(counts[static_cast<std::size_t>(e)] == 0);
  }
  for (std::int32_t node : {tree.root, 0}) {
    std::vector<posetree_segment> segments(20000);
    std::vector<std::int32_t> exemplars(tree.leaf_count);
    posetree_region_request q;
    posetree_region_request_init(&q);
    q.nodes = &node;
    q.node_count = 1;
    q.min_length = 2;
    posetree_region_result r;
    posetree_region_result_init(&r);
    r.segments = segments.data();
    r.segment_capacity = segments.size();
    r.exemplars = exemplars.data();
    r.exemplar_capacity = exemplars.size();
    REQUIRE(posetree_region(h.index, &q, &r) == POSETREE_OK);
    const auto* expected =
        ref.ask(pr::RequestBody::RegionRequest,
                [&](fb::FlatBufferBuilder& b) {
                  return pr::CreateRegionRequest(b, b.CreateVector(&node, 1), 2).Union();
                })
            .body_as_RegionResponse();
    CHECK(r.total_segments == expected->total_segments());
    CHECK(r.total_frames == expected->total_frames());
    REQUIRE(r.segment_count == expected->segments()->size());
    REQUIRE(r.segment_count > 0);
    for (std::size_t s = 0; s < r.segment_count; ++s) {
      const pr::Segment* x = expected->segments()->Get(static_cast<fb::uoffset_t>(s));
      CHECK((segments[s].clip == x->clip() && segments[s].start == x->start() &&
             segments[s].end == x->end() && segments[s].centre == x->centre()));
    }
    CHECK(r.exemplar_count == expected->exemplars()->size());
  }
  const posetree_frame_ref frames[2] = {{0, 3}, {1, 7}};
  std::vector<float> positions(96);
  posetree_poses_request pq;
  posetree_poses_request_init(&pq);
  pq.frames = frames;
  pq.frame_count = 2;
  posetree_positions_result pr_;
  posetree_positions_result_init(&pr_);
  pr_.positions = positions.data();
  pr_.position_capacity = positions.size();
  REQUIRE(posetree_poses(h.index, &pq, &pr_) == POSETREE_OK);
  const auto* poses =
      ref.ask(pr::RequestBody::PosesRequest,
              [&](fb::FlatBufferBuilder& b) {
                const pr::FrameRef f[2] = {{0, 3}, {1, 7}};
                return pr::CreatePosesRequest(b, b.CreateVectorOfStructs(f, 2)).Union();
              })
          .body_as_PosesResponse();
  CHECK(std::vector<float>(poses->positions()->begin(), poses->positions()->end()) == positions);

  std::vector<float> clip_positions(10 * 48);
  posetree_clip_request cq;
  posetree_clip_request_init(&cq);
  cq.clip = 1;
  cq.start = 5;
  cq.count = 10;
  pr_.positions = clip_positions.data();
  pr_.position_capacity = clip_positions.size();
  REQUIRE(posetree_clip(h.index, &cq, &pr_) == POSETREE_OK);
  const auto* clip =
      ref.ask(pr::RequestBody::ClipRequest,
              [&](fb::FlatBufferBuilder& b) { return pr::CreateClipRequest(b, 1, 5, 10).Union(); })
          .body_as_ClipResponse();
  CHECK(pr_.position_count == 480);
  CHECK(pr_.fps == clip->fps());
  CHECK(std::vector<float>(clip->positions()->begin(), clip->positions()->end()) == clip_positions);
}
