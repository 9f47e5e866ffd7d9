// posetreed end to end: a daemon over a tiny index, every request type checked against direct
// library calls, from both socket kinds (hostile messages and reloads: daemon_robustness_test).
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "daemon_process.h"
#include "daemon_test_support.h"
#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/client/client.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/daemon/served_index.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/model_file.h"
#include "posetree/format/index_contents.h"
#include "test_support.h"

namespace {

namespace pr = posetree::protocol;
using posetree::IndexView;
using posetree::MappedIndex;
using posetree::client::Client;
using posetree::client::Reply;
using posetree::test::DaemonProcess;
using posetree::test::Direct;
using posetree::test::log_path;
using posetree::test::open_direct;
using posetree::test::raw_socket_call;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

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

// The leaves below `node` with the tree hung from `root`, by a search independent of the daemon's.
std::set<int> leaves_below(const posetree::UnrootedTree& tree, int root, int node) {
  const auto adjacency = tree.adjacency();
  std::vector<int> parent(static_cast<std::size_t>(tree.node_count), -2);
  std::vector<int> queue = {root};
  parent[root] = -1;
  for (std::size_t q = 0; q < queue.size(); ++q) {
    for (const int n : adjacency[queue[q]]) {
      if (parent[n] != -2) continue;
      parent[n] = queue[q];
      queue.push_back(n);
    }
  }
  std::set<int> out;
  for (int leaf = 0; leaf < tree.leaf_count; ++leaf) {
    for (int n = leaf; n != -1; n = parent[n]) {
      if (n == node) {
        out.insert(leaf);
        break;
      }
    }
  }
  return out;
}

// Frames (library numbering) covered by a Region reply.
std::vector<std::int64_t> region_frames(const IndexView& v, const pr::RegionResponse* region) {
  std::vector<std::int64_t> frames;
  for (const pr::Segment* s : *region->segments()) {
    const std::int64_t first = v.clips()[s->clip()].first_frame;
    for (std::uint32_t f = s->start(); f < s->end(); ++f) frames.push_back(first + f);
  }
  return frames;
}

}  // namespace

TEST_CASE("daemon answers Info, Tree, CenterView, Poses and Clip as the index says") {
  const Direct d = open_direct(kTinyIndex);
  DaemonProcess daemon(kTinyIndex, log_path("basic"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());

  const Reply info = client.info();
  REQUIRE(info.ok());
  const auto* i = info.body<pr::InfoResponse>();
  CHECK(i->frame_count() == static_cast<std::uint64_t>(d.view.frame_count()));
  CHECK(i->exemplar_count() == d.view.exemplar_count());
  REQUIRE(i->clips()->size() == d.view.clips().size());
  CHECK(i->clips()->Get(1)->name()->str() == std::string(d.view.clips()[1].name));
  CHECK(i->has_codes());
  CHECK(i->window_frames() == 61);

  const Reply tree = client.tree();
  REQUIRE(tree.ok());
  const auto* t = tree.body<pr::TreeResponse>();
  const posetree::UnrootedTree& direct_tree = d.view.tree();
  REQUIRE(t->edges()->size() == direct_tree.edges.size());
  for (std::size_t e = 0; e < direct_tree.edges.size(); ++e) {
    CHECK(t->edges()->Get(e)->a() == direct_tree.edges[e][0]);
    CHECK(t->edges()->Get(e)->b() == direct_tree.edges[e][1]);
  }
  REQUIRE(t->leaf_exemplars()->size() == static_cast<std::uint32_t>(direct_tree.leaf_count));
  for (int leaf = 0; leaf < direct_tree.leaf_count; ++leaf) {
    const pr::FrameRef* f = t->leaf_exemplars()->Get(leaf);
    CHECK(d.view.clips()[f->clip()].first_frame + f->frame() == d.view.exemplar_frame(leaf));
  }
  CHECK(t->layout()->size() == static_cast<std::uint32_t>(direct_tree.node_count));
  CHECK(t->parent()->Get(t->root()) == -1);

  for (const int e : {0, 7, d.view.tree().leaf_count - 1}) {
    const Reply center = client.center(e);
    REQUIRE(center.ok());
    const auto* c = center.body<pr::CenterViewResponse>();
    const std::vector<int> bfs = direct_tree.edge_counts_from(e);  // independent of the matrix
    REQUIRE(c->edge_counts()->size() == static_cast<std::uint32_t>(direct_tree.leaf_count));
    for (int o = 0; o < direct_tree.leaf_count; ++o) CHECK(c->edge_counts()->Get(o) == bfs[o]);
  }

  const std::vector<pr::FrameRef> refs = {pr::FrameRef(0, 0), pr::FrameRef(1, 17),
                                          pr::FrameRef(2, 3)};
  const Reply poses = client.poses(refs);
  REQUIRE(poses.ok());
  const auto* p = poses.body<pr::PosesResponse>()->positions();
  REQUIRE(p->size() == refs.size() * posetree::kPoseFloats);
  for (std::size_t r = 0; r < refs.size(); ++r) {
    const float* pose = d.view.pose(d.view.clips()[refs[r].clip()].first_frame + refs[r].frame());
    for (int k = 0; k < posetree::kPoseFloats; ++k)
      CHECK(p->Get(r * posetree::kPoseFloats + k) == pose[k]);
  }

  const Reply clip = client.clip(1, 10, 25);
  REQUIRE(clip.ok());
  const auto* cp = clip.body<pr::ClipResponse>()->positions();
  REQUIRE(cp->size() == 25u * posetree::kPoseFloats);
  CHECK(cp->Get(0) == d.view.pose(d.view.clips()[1].first_frame + 10)[0]);
  CHECK(cp->Get(cp->size() - 1) == d.view.pose(d.view.clips()[1].first_frame + 34)[47]);

  const Reply stats = client.stats();
  REQUIRE(stats.ok());
  const auto* s = stats.body<pr::StatsResponse>();
  std::map<std::string, std::uint64_t> served;
  for (const pr::RequestStats* r : *s->requests()) served[r->type()->str()] = r->served();
  CHECK(served["info"] == 1);
  CHECK(served["center"] == 3);
  CHECK(served["tree"] == 1);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("daemon regions hold exactly the frames of their exemplars' clusters") {
  const Direct d = open_direct(kTinyIndex);
  DaemonProcess daemon(kTinyIndex, log_path("region"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const int root = client.tree().body<pr::TreeResponse>()->root();

  for (const int leaf : {0, 5, 100}) {
    const Reply region = client.region({leaf});
    REQUIRE(region.ok());
    std::vector<std::int64_t> frames = region_frames(d.view, region.body<pr::RegionResponse>());
    std::vector<std::int64_t> expected;
    for (std::int64_t f = 0; f < d.view.frame_count(); ++f)
      if (d.view.cluster_of(f) == leaf) expected.push_back(f);
    CHECK(frames == expected);
  }
  // An inner node stands for the leaves below it; segments are maximal and do not touch.
  const int inner = d.view.tree().leaf_count + 10;
  const std::set<int> below = leaves_below(d.view.tree(), root, inner);
  const Reply region = client.region({inner});
  REQUIRE(region.ok());
  const auto* r = region.body<pr::RegionResponse>();
  CHECK(std::set<int>(r->exemplars()->begin(), r->exemplars()->end()) == below);
  std::vector<std::int64_t> expected;
  for (std::int64_t f = 0; f < d.view.frame_count(); ++f)
    if (below.count(d.view.cluster_of(f))) expected.push_back(f);
  CHECK(region_frames(d.view, r) == expected);
  CHECK(r->total_frames() == expected.size());
  for (std::uint32_t s = 1; s < r->segments()->size(); ++s) {
    const pr::Segment* a = r->segments()->Get(s - 1);
    const pr::Segment* b = r->segments()->Get(s);
    CHECK((a->clip() != b->clip() || a->end() < b->start()));
  }
  // min_length drops short segments.
  const Reply longer = client.region({inner}, 5);
  REQUIRE(longer.ok());
  for (const pr::Segment* s : *longer.body<pr::RegionResponse>()->segments())
    CHECK(s->end() - s->start() >= 5);
  // The whole tree is the whole library; nodes that nest or repeat count once (100,000 of them
  // cost one pass over the leaves, not 100,000).
  const Reply all = client.region({root});
  REQUIRE(all.ok());
  CHECK(all.body<pr::RegionResponse>()->total_frames() ==
        static_cast<std::uint64_t>(d.view.frame_count()));
  std::vector<int> nested(100000, root);
  nested[7] = inner;
  nested[99] = 3;
  const Reply repeated = client.region(nested);
  REQUIRE(repeated.ok());
  CHECK(repeated.body<pr::RegionResponse>()->total_frames() ==
        static_cast<std::uint64_t>(d.view.frame_count()));
  CHECK(repeated.body<pr::RegionResponse>()->exemplars()->size() ==
        static_cast<std::uint32_t>(d.view.exemplar_count()));
  const Reply pair = client.region({inner, 3, inner});
  REQUIRE(pair.ok());
  std::set<int> expected_pair = below;
  expected_pair.insert(3);
  const auto* pe = pair.body<pr::RegionResponse>()->exemplars();
  CHECK(std::set<int>(pe->begin(), pe->end()) == expected_pair);
  CHECK(pe->size() == expected_pair.size());
}

TEST_CASE("daemon KNN equals a brute-force ranking, by frame, code and window") {
  const Direct d = open_direct(kTinyIndex);
  DaemonProcess daemon(kTinyIndex, log_path("knn"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());

  // The longest clip holds the query, far enough from its ends for a whole window.
  std::uint32_t big = 0;
  for (std::uint32_t c = 0; c < d.view.clips().size(); ++c)
    if (d.view.clips()[c].frame_count > d.view.clips()[big].frame_count) big = c;
  REQUIRE(d.view.clips()[big].frame_count > 250);
  const pr::FrameRef query(big, 120);
  const std::int64_t q = d.view.clips()[big].first_frame + 120;
  posetree::client::KnnOptions options;
  options.k = 12;
  const Reply knn = client.knn_frame(query, options);
  INFO(knn.error());
  REQUIRE(knn.ok());
  const auto* matches = knn.body<pr::KnnResponse>()->matches();
  REQUIRE(matches->size() == 12);
  // A frame's own window is its first result.
  CHECK(matches->Get(0)->clip() == big);
  CHECK(matches->Get(0)->frame() == 120);
  CHECK(matches->Get(0)->distance() == 0.0f);

  // Brute force: every frame by distance, then greedily one per 61-frame neighbourhood of a clip.
  std::vector<std::int64_t> order(static_cast<std::size_t>(d.view.frame_count()));
  for (std::size_t f = 0; f < order.size(); ++f) order[f] = static_cast<std::int64_t>(f);
  std::vector<float> dist(order.size());
  for (std::size_t f = 0; f < order.size(); ++f) dist[f] = code_distance(d.view, q, order[f]);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return dist[a] < dist[b]; });
  std::vector<std::int64_t> picked;
  for (const std::int64_t f : order) {
    bool apart = true;
    for (const std::int64_t p : picked)
      if (clip_of(d.view, p) == clip_of(d.view, f) && std::llabs(p - f) < 61) apart = false;
    if (apart) picked.push_back(f);
    if (picked.size() == 12) break;
  }
  for (std::uint32_t m = 0; m < 12; ++m) {
    const pr::Match* match = matches->Get(m);
    CHECK(d.view.clips()[match->clip()].first_frame + match->frame() == picked[m]);
    CHECK(match->distance() == Approx(dist[picked[m]]).margin(1e-4));
  }

  // min_gap 0 lets neighbours in: the query's own neighbours are then among the results.
  options.min_gap = 0;
  const Reply close = client.knn_frame(query, options);
  REQUIRE(close.ok());
  int same_clip_near = 0;
  for (const pr::Match* m : *close.body<pr::KnnResponse>()->matches())
    same_clip_near += m->clip() == big && std::abs(static_cast<int>(m->frame()) - 120) < 61;
  CHECK(same_clip_near >= 2);

  // By code: the stored code of the frame gives the same ranking.
  options.min_gap = -1;
  const std::vector<float> code(d.view.code(q), d.view.code(q) + posetree::kCodeDimension);
  const Reply by_code = client.knn_code(code, options);
  REQUIRE(by_code.ok());
  for (std::uint32_t m = 0; m < 12; ++m)
    CHECK(by_code.body<pr::KnnResponse>()->matches()->Get(m)->frame() == matches->Get(m)->frame());

  // By window: the daemon's code of a raw window equals the encoder's code of the same poses.
  std::vector<float> window;
  for (std::int64_t f = q - 30; f <= q + 30; ++f)
    window.insert(window.end(), d.view.pose(f), d.view.pose(f) + posetree::kPoseFloats);
  const Reply by_window = client.knn_window(window, 30.0f, options);
  REQUIRE(by_window.ok());
  auto model = posetree::encoder::deserialize_model(d.view.encoder(), "encoder");
  REQUIRE(model.ok());
  posetree::encoder::EncodeWorkspace tape;
  std::vector<float> codes(61 * posetree::kCodeDimension);
  REQUIRE(
      posetree::encoder::encode_stretch(model.value(), window.data(), 61, codes.data(), tape).ok());
  const auto* query_code = by_window.body<pr::KnnResponse>()->query_code();
  REQUIRE(query_code->size() == static_cast<std::uint32_t>(posetree::kCodeDimension));
  for (int k = 0; k < posetree::kCodeDimension; ++k)
    CHECK(query_code->Get(k) == Approx(codes[30 * posetree::kCodeDimension + k]).margin(1e-4));

  // Scope Region: every result's exemplar lies in the region.
  options.scope = pr::Scope::Region;
  options.region_nodes = {d.view.tree().leaf_count + 3};
  const Reply scoped = client.knn_frame(query, options);
  REQUIRE(scoped.ok());
  const std::set<int> below = leaves_below(
      d.view.tree(), client.tree().body<pr::TreeResponse>()->root(), options.region_nodes[0]);
  for (const pr::Match* m : *scoped.body<pr::KnnResponse>()->matches())
    CHECK(below.count(d.view.cluster_of(d.view.clips()[m->clip()].first_frame + m->frame())));

  // Scope Motions: only the listed motions come back, nearest first.
  options.scope = pr::Scope::Motions;
  options.motions = {pr::FrameRef(0, 5), pr::FrameRef(2, 30), pr::FrameRef(big, 120)};
  options.k = 3;
  const Reply listed = client.knn_frame(query, options);
  REQUIRE(listed.ok());
  const auto* lm = listed.body<pr::KnnResponse>()->matches();
  REQUIRE(lm->size() == 3);
  CHECK(lm->Get(0)->frame() == 120);
  CHECK(lm->Get(1)->distance() <= lm->Get(2)->distance());
}

TEST_CASE("daemon recluster recovers clearly separated groups and equals direct AP") {
  const Direct d = open_direct(kTinyIndex);
  DaemonProcess daemon(kTinyIndex, log_path("recluster"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());

  // Three seeds far apart in code space, each with its 4 nearest frames: three tight groups.
  const std::int64_t n = d.view.frame_count();
  std::vector<std::int64_t> seeds = {0};
  while (seeds.size() < 3) {
    std::int64_t best = 0;
    float best_d = -1;
    for (std::int64_t f = 0; f < n; ++f) {
      float nearest = 1e30f;
      for (const std::int64_t s : seeds) nearest = std::min(nearest, code_distance(d.view, s, f));
      if (nearest > best_d) best_d = nearest, best = f;
    }
    seeds.push_back(best);
  }
  std::vector<pr::FrameRef> motions;
  std::vector<int> group;
  std::vector<std::int64_t> frames;
  for (int g = 0; g < 3; ++g) {
    std::vector<std::int64_t> by(static_cast<std::size_t>(n));
    for (std::int64_t f = 0; f < n; ++f) by[f] = f;
    std::partial_sort(by.begin(), by.begin() + 5, by.end(), [&](auto a, auto b) {
      return code_distance(d.view, seeds[g], a) < code_distance(d.view, seeds[g], b);
    });
    for (int m = 0; m < 5; ++m) {
      const std::int32_t c = clip_of(d.view, by[m]);
      motions.emplace_back(c, static_cast<std::uint32_t>(by[m] - d.view.clips()[c].first_frame));
      group.push_back(g);
      frames.push_back(by[m]);
    }
  }
  posetree::client::ReclusterOptions options;
  const Reply reply = client.recluster_motions(motions, options);
  REQUIRE(reply.ok());
  const auto* r = reply.body<pr::ReclusterResponse>();
  REQUIRE(r->labels()->size() == motions.size());
  CHECK(r->clusters()->size() == 3);
  for (std::size_t a = 0; a < motions.size(); ++a)
    for (std::size_t b = 0; b < motions.size(); ++b)
      CHECK((r->labels()->Get(a) == r->labels()->Get(b)) == (group[a] == group[b]));

  // The same similarities through the library directly give the same exemplars.
  const auto m = static_cast<std::int64_t>(frames.size());
  std::vector<double> similarity(static_cast<std::size_t>(m * m), 0.0);
  for (std::int64_t a = 0; a < m; ++a) {
    for (std::int64_t b = 0; b < m; ++b) {
      using Code = Eigen::Matrix<float, posetree::kCodeDimension, 1>;
      const Eigen::Map<const Code> za(d.view.code(frames[a])), zb(d.view.code(frames[b]));
      similarity[a * m + b] = a == b ? 0.0 : -static_cast<double>((za - zb).squaredNorm());
    }
  }
  posetree::ApOptions ap;
  ap.threads = 1;
  ap.delta = 1.0;
  auto direct = posetree::affinity_propagation(similarity, m, ap);
  REQUIRE(direct.ok());
  std::vector<std::uint32_t> exemplars;
  for (const pr::Cluster* c : *r->clusters()) exemplars.push_back(c->exemplar());
  CHECK(std::vector<std::int64_t>(exemplars.begin(), exemplars.end()) == direct.value().exemplars);

  // A region's segments can be clustered too.
  const Reply region = client.recluster_region({d.view.tree().leaf_count + 2}, options);
  REQUIRE(region.ok());
  CHECK(region.body<pr::ReclusterResponse>()->labels()->size() ==
        region.body<pr::ReclusterResponse>()->motions()->size());
}

TEST_CASE("daemon with one thread answers from its main loop, for REQ and DEALER clients") {
  const Direct d = open_direct(kTinyIndex);
  DaemonProcess daemon(kTinyIndex, log_path("direct"), 1);
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const Reply info = client.info();
  REQUIRE(info.ok());
  CHECK(info.body<pr::InfoResponse>()->frame_count() ==
        static_cast<std::uint64_t>(d.view.frame_count()));
  posetree::client::KnnOptions options;
  const Reply knn = client.knn_frame(pr::FrameRef(0, 10), options);
  REQUIRE(knn.ok());
  CHECK(knn.body<pr::KnnResponse>()->matches()->Get(0)->frame() == 10);
  CHECK(client.center(-3).status() == pr::StatusCode::OutOfRange);
  flatbuffers::FlatBufferBuilder b;
  b.Finish(
      pr::CreateRequest(b, 5, 1, pr::RequestBody::TreeRequest, pr::CreateTreeRequest(b).Union()),
      pr::kRequestIdentifier);
  const Reply parsed = raw_socket_call(daemon.endpoint(), zmq::socket_type::req, b);
  REQUIRE(parsed.ok());
  CHECK(parsed.response()->id() == 5);
  CHECK(daemon.stop() == 0);
}
