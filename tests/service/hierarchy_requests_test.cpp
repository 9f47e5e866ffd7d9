// Requests on every level of a hierarchical index (the daemon/levels-index fixture: the tiny
// index's library with --max-leaves 12), against answers computed here from the index's arrays.
#include <algorithm>
#include <map>
#include <memory>
#include <set>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/daemon/query_handler.h"
#include "posetree/daemon/served_index.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using posetree::daemon::ServedIndex;

constexpr const char* kLevelsIndex = POSETREE_LEVELS_TEST_INDEX;
constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

std::shared_ptr<const ServedIndex> load(const char* path) {
  auto loaded = ServedIndex::load(path);
  REQUIRE(loaded.ok());
  return loaded.value();
}

// Answers one request in process; the reply's bytes are copied out of the workspace.
class Handler {
 public:
  explicit Handler(std::shared_ptr<const ServedIndex> index) : index_(std::move(index)) {}

  template <class Make>
  const pr::Response* ask(pr::RequestBody type, Make&& make) {
    fb::FlatBufferBuilder b;
    const fb::Offset<void> body = make(b);
    b.Finish(pr::CreateRequest(b, 7, 1, type, body), pr::kRequestIdentifier);
    const auto handled = posetree::daemon::handle_request(*index_, b.GetBufferPointer(),
                                                          b.GetSize(), limits_, stats_, ws_);
    reply_.assign(handled.data, handled.data + handled.size);
    return fb::GetRoot<pr::Response>(reply_.data());
  }
  const pr::TreeResponse* tree(const pr::TreeRef* ref) {
    const auto* r = ask(pr::RequestBody::TreeRequest, [&](fb::FlatBufferBuilder& b) {
      return pr::CreateTreeRequest(b, ref).Union();
    });
    REQUIRE(r->status() == pr::StatusCode::Ok);
    return r->body_as_TreeResponse();
  }
  const pr::RegionResponse* region(const pr::TreeRef* ref, std::vector<int> nodes) {
    const auto* r = ask(pr::RequestBody::RegionRequest, [&](fb::FlatBufferBuilder& b) {
      return pr::CreateRegionRequest(b, b.CreateVector(nodes), 1, 100000, ref).Union();
    });
    REQUIRE(r->status() == pr::StatusCode::Ok);
    return r->body_as_RegionResponse();
  }

 private:
  std::shared_ptr<const ServedIndex> index_;
  posetree::daemon::Limits limits_;
  posetree::daemon::RequestStats stats_;
  posetree::daemon::Workspace ws_;
  std::vector<std::uint8_t> reply_;
};

// The exemplar of `level` above each frame, from the index's arrays: its level-0 exemplar,
// then each level's owner in turn.
std::vector<std::int64_t> ancestors(const ServedIndex& index, int level) {
  const posetree::IndexView& v = index.view();
  std::vector<std::int64_t> up(static_cast<std::size_t>(v.frame_count()));
  for (std::int64_t f = 0; f < v.frame_count(); ++f) {
    std::int64_t node = v.cluster_of(f);
    for (int k = 1; k <= level; ++k) node = v.levels()[k - 1].below_owner[node];
    up[static_cast<std::size_t>(f)] = node;
  }
  return up;
}

std::set<std::int64_t> region_frames(const ServedIndex& index, const pr::RegionResponse* r) {
  std::set<std::int64_t> frames;
  for (const pr::Segment* s : *r->segments()) {
    const std::int64_t first = index.first_frame(static_cast<std::int32_t>(s->clip()));
    for (std::uint32_t f = s->start(); f < s->end(); ++f) frames.insert(first + f);
  }
  return frames;
}

}  // namespace

TEST_CASE("a hierarchical index: levels shrink to a top tree of at most --max-leaves") {
  const auto index = load(kLevelsIndex);
  REQUIRE(index->level_count() >= 3);
  for (int k = 1; k < index->level_count(); ++k)
    CHECK(index->level_size(k) < index->level_size(k - 1));
  CHECK(index->top_tree().leaf_count() <= 12);
  CHECK(index->top_tree().leaf_count() == index->level_size(index->level_count() - 1));
  auto mapped = posetree::MappedIndex::open(kLevelsIndex, false);
  REQUIRE(mapped.ok());
  CHECK(mapped.value().version() == 3);
  CHECK(mapped.value().has(posetree::SectionType::kHierarchy));
}

TEST_CASE("Region of each top-level leaf returns exactly the frames below it") {
  const auto index = load(kLevelsIndex);
  Handler h(index);
  const int top = index->level_count() - 1;
  const std::vector<std::int64_t> above = ancestors(*index, top);
  const pr::TreeResponse* tree = h.tree(nullptr);
  REQUIRE(tree->leaf_level() == static_cast<std::uint32_t>(top));
  // Copied out: each request's reply replaces the one before.
  const std::uint32_t leaves = tree->leaf_count();
  const int root = tree->root();
  const std::vector<std::uint64_t> frames_below(tree->leaf_frames()->begin(),
                                                tree->leaf_frames()->end());
  const std::vector<std::uint32_t> nodes(tree->leaf_nodes()->begin(), tree->leaf_nodes()->end());
  std::int64_t covered = 0;
  for (std::uint32_t leaf = 0; leaf < leaves; ++leaf) {
    const std::int64_t node = nodes[leaf];
    std::set<std::int64_t> want;
    for (std::size_t f = 0; f < above.size(); ++f)
      if (above[f] == node) want.insert(static_cast<std::int64_t>(f));
    const pr::RegionResponse* r = h.region(nullptr, {static_cast<int>(leaf)});
    CHECK(region_frames(*index, r) == want);
    CHECK(r->total_frames() == want.size());
    CHECK(frames_below[leaf] == want.size());
    REQUIRE(r->leaves()->size() == 1);
    CHECK(r->leaves()->Get(0) == static_cast<int>(leaf));
    covered += static_cast<std::int64_t>(want.size());
  }
  CHECK(covered == index->frame_count());
  // The root stands for the whole library.
  CHECK(h.region(nullptr, {root})->total_frames() ==
        static_cast<std::uint64_t>(index->frame_count()));
}

TEST_CASE("every group's tree has its owner's members as leaves, and opens one level down") {
  const auto index = load(kLevelsIndex);
  Handler h(index);
  const posetree::IndexView& v = index->view();
  for (int level = 1; level < index->level_count(); ++level) {
    const posetree::HierarchyLevelView& l = v.levels()[level - 1];
    const std::vector<std::int64_t> above = ancestors(*index, level);
    for (std::int64_t j = 0; j < l.count; ++j) {
      const pr::TreeRef ref(static_cast<std::uint32_t>(level), static_cast<std::uint32_t>(j));
      const pr::TreeResponse* t = h.tree(&ref);
      REQUIRE(t->tree() != nullptr);
      CHECK(t->tree()->level() == static_cast<std::uint32_t>(level));
      CHECK(t->leaf_level() == static_cast<std::uint32_t>(level - 1));
      std::vector<std::int64_t> members;
      for (std::int64_t i = 0; i < l.below_count; ++i)
        if (l.below_owner[i] == j) members.push_back(i);
      REQUIRE(t->leaf_count() == members.size());
      bool owner_seen = false;
      for (std::uint32_t i = 0; i < t->leaf_count(); ++i) {
        CHECK(t->leaf_nodes()->Get(i) == members[i]);
        const std::int64_t frame = index->level_exemplar_frame(level - 1, members[i]);
        const pr::FrameRef* f = t->leaf_exemplars()->Get(i);
        CHECK(index->first_frame(static_cast<std::int32_t>(f->clip())) + f->frame() == frame);
        owner_seen = owner_seen || frame == l.exemplars[j];
      }
      CHECK(owner_seen);
      // All of the group's leaves together are the frames below its owner.
      std::vector<int> all(t->leaf_count());
      for (std::uint32_t i = 0; i < t->leaf_count(); ++i) all[i] = static_cast<int>(i);
      std::set<std::int64_t> want;
      for (std::size_t f = 0; f < above.size(); ++f)
        if (above[f] == j) want.insert(static_cast<std::int64_t>(f));
      CHECK(region_frames(*index, h.region(&ref, all)) == want);
    }
  }
}

TEST_CASE("CenterView in a group's tree counts edges within that tree") {
  const auto index = load(kLevelsIndex);
  Handler h(index);
  int checked = 0;
  const posetree::HierarchyLevelView& l = index->view().levels()[0];
  for (std::int64_t j = 0; j < l.count && checked < 20; ++j) {
    if (l.member_count(j) < 3) continue;
    const posetree::UnrootedTree tree = l.group_tree(j);
    const pr::TreeRef ref(1, static_cast<std::uint32_t>(j));
    for (int leaf = 0; leaf < tree.leaf_count; ++leaf) {
      const auto* r = h.ask(pr::RequestBody::CenterViewRequest, [&](fb::FlatBufferBuilder& b) {
        return pr::CreateCenterViewRequest(b, leaf, &ref).Union();
      });
      REQUIRE(r->status() == pr::StatusCode::Ok);
      const auto* counts = r->body_as_CenterViewResponse()->edge_counts();
      const std::vector<int> bfs = tree.edge_counts_from(leaf);
      REQUIRE(counts->size() == static_cast<std::uint32_t>(tree.leaf_count));
      for (int o = 0; o < tree.leaf_count; ++o) CHECK(counts->Get(o) == bfs[o]);
    }
    ++checked;
  }
  CHECK(checked > 0);
}

TEST_CASE("KNN scoped to a group's region returns only frames below it") {
  const auto index = load(kLevelsIndex);
  Handler h(index);
  const posetree::HierarchyLevelView& l = index->view().levels()[0];
  const std::int64_t j = std::max_element(l.member_begin.begin() + 1, l.member_begin.end()) -
                         l.member_begin.begin() - 1;  // any group; the last non-empty one
  const pr::TreeRef ref(1, static_cast<std::uint32_t>(j));
  const pr::FrameRef query(0, 10);
  const auto* r = h.ask(pr::RequestBody::KnnRequest, [&](fb::FlatBufferBuilder& b) {
    const std::vector<int> root = {0};  // leaf 0 of that group's tree
    const auto q = pr::CreateFrameQuery(b, &query).Union();
    return pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, q, 30, pr::Scope::Region,
                                b.CreateVector(root), 0, 0, false, &ref)
        .Union();
  });
  REQUIRE(r->status() == pr::StatusCode::Ok);
  const std::int64_t leaf0 = l.members[static_cast<std::size_t>(l.member_begin[j])];
  const posetree::IndexView& v = index->view();
  REQUIRE(r->body_as_KnnResponse()->matches()->size() > 0);
  for (const pr::Match* m : *r->body_as_KnnResponse()->matches()) {
    const std::int64_t f = index->first_frame(static_cast<std::int32_t>(m->clip())) + m->frame();
    CHECK(v.cluster_of(f) == leaf0);
  }
}

TEST_CASE("a tree the index does not have is OutOfRange, naming the level or node") {
  Handler levels(load(kLevelsIndex));
  const pr::TreeRef deep(99, 0), far(1, 1u << 30);
  const auto* r = levels.ask(pr::RequestBody::TreeRequest, [&](fb::FlatBufferBuilder& b) {
    return pr::CreateTreeRequest(b, &deep).Union();
  });
  CHECK(r->status() == pr::StatusCode::OutOfRange);
  CHECK(std::string(r->message()->c_str()).find("tree level 99 is not in 1..") !=
        std::string::npos);
  r = levels.ask(pr::RequestBody::RegionRequest, [&](fb::FlatBufferBuilder& b) {
    const std::vector<int> nodes = {0};
    return pr::CreateRegionRequest(b, b.CreateVector(nodes), 1, 10, &far).Union();
  });
  CHECK(r->status() == pr::StatusCode::OutOfRange);
  CHECK(std::string(r->message()->c_str()).find("is not an exemplar of level 1") !=
        std::string::npos);
  Handler flat(load(kTinyIndex));
  const pr::TreeRef one(1, 0);
  r = flat.ask(pr::RequestBody::CenterViewRequest, [&](fb::FlatBufferBuilder& b) {
    return pr::CreateCenterViewRequest(b, 0, &one).Union();
  });
  CHECK(r->status() == pr::StatusCode::OutOfRange);
  CHECK(std::string(r->message()->c_str()).find("the index has one level") != std::string::npos);
}
