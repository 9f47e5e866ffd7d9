#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/tree_preorder.h"
#include "posetree/format/index_contents.h"
#include "posetree/import/motion_importer.h"
#include "posetree/tree/quartet_maxcut.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

// A real small index: one bundled clip, its AP exemplars, their wQMC tree, made-up codes.
IndexContents small_contents() {
  Result<ImportReport> report =
      import_motions({test::source_path("data/cmu/bvh-daz/09_01.bvh")}, ImportOptions{});
  REQUIRE(report.ok());
  IndexContents c;
  c.metadata_json = R"({"tool": "posetree test"})";
  c.clips = report.value().poses.clips;
  c.poses = report.value().poses.poses;
  const auto n = static_cast<std::int64_t>(c.poses.size() / kPoseFloats);
  Result<ApResult> ap = abstract_poses(c.poses.data(), n, ApOptions{});
  REQUIRE(ap.ok());
  c.exemplars = ap.value().exemplars;
  for (std::int64_t label : ap.value().labels) {
    c.frame_cluster.push_back(static_cast<std::int32_t>(
        std::lower_bound(c.exemplars.begin(), c.exemplars.end(), label) - c.exemplars.begin()));
  }
  std::vector<const float*> ex;
  for (std::int64_t f : c.exemplars) ex.push_back(&c.poses[f * kPoseFloats]);
  c.tree = quartet_maxcut_tree(static_cast<int>(ex.size()),
                               pose_quartets(ex, QuartetOptions{}, nullptr), MaxCutOptions{});
  for (std::int64_t i = 0; i < n * kCodeDimension; ++i)
    c.codes.push_back(static_cast<float>(i % 97) / 97.0f);
  c.encoder = "model bytes";
  return c;
}

// `contents` written into `bytes` as a file and read back (the view points into `bytes`).
Result<IndexView> view_of(const IndexContents& contents, std::string& bytes) {
  Result<std::vector<IndexSection>> sections = encode_contents(contents);
  REQUIRE(sections.ok());
  bytes = encode_index(sections.value()).value();
  Result<MappedIndex> m = MappedIndex::view(bytes.data(), bytes.size(), "x.ptree", true);
  REQUIRE(m.ok());
  return IndexView::from(m.value());
}

// Why the reader refuses `bad` (written into `bytes`), which must be a corrupt section.
std::string refusal(const IndexContents& bad, std::string& bytes) {
  Result<IndexView> r = view_of(bad, bytes);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error().code == kIndexCorrupt);
  return r.error().message;
}

}  // namespace

TEST_CASE("index contents survive the file and are checked on the way in", "[index]") {
  const IndexContents c = small_contents();
  REQUIRE(c.exemplars.size() >= 2);
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  REQUIRE(sections.ok());
  const std::string path = test::write_temp_file("small.ptree", "");
  REQUIRE(write_index_file(path, sections.value()).ok());
  Result<MappedIndex> mapped = MappedIndex::open(path, true);
  REQUIRE(mapped.ok());
  Result<IndexView> view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  const IndexView& v = view.value();
  CHECK(v.frame_count() == 38);
  CHECK(v.metadata_json() == c.metadata_json);
  REQUIRE(v.clips().size() == 1);
  CHECK(v.clips()[0].name == "09_01");
  CHECK(v.clips()[0].frame_count == 38);
  CHECK(v.clips()[0].fps == 30);
  CHECK_THAT(std::string(v.clips()[0].source), Contains("09_01.bvh"));
  CHECK(std::memcmp(v.pose(0), c.poses.data(), c.poses.size() * sizeof(float)) == 0);
  CHECK(v.exemplar_count() == static_cast<std::int64_t>(c.exemplars.size()));
  for (std::int64_t f = 0; f < v.frame_count(); ++f) CHECK(v.cluster_of(f) == c.frame_cluster[f]);
  for (int a = 0; a < v.exemplar_count(); ++a) CHECK(v.exemplar_frame(a) == c.exemplars[a]);
  CHECK(mapped.value().version() == 2);
  CHECK_FALSE(mapped.value().has(SectionType::kTreeDistances));  // no K x K section in version 2
  CHECK(v.tree().edges == c.tree.edges);
  REQUIRE(v.has_codes());
  CHECK(v.code(37)[5] == c.codes[37 * kCodeDimension + 5]);
  CHECK(v.encoder() == "model bytes");
}

TEST_CASE("index contents that disagree are refused, naming the section", "[index]") {
  const IndexContents good = small_contents();
  std::string bytes;  // the checksums are fine: the contents themselves are wrong
  IndexContents c = good;
  c.frame_cluster[3] = static_cast<std::int32_t>(c.exemplars.size());
  CHECK_THAT(refusal(c, bytes), Contains("corrupt section frame_cluster: frame 3"));
  c = good;
  c.clips[0].frame_count -= 1;
  CHECK_THAT(refusal(c, bytes), Contains("corrupt section clips"));
  c = good;
  c.poses[7] = std::nanf("");
  CHECK_THAT(refusal(c, bytes), Contains("corrupt section poses: NaN"));
  c = good;
  std::swap(c.exemplars.front(), c.exemplars.back());
  CHECK_THAT(refusal(c, bytes), Contains("corrupt section exemplars"));
  c = good;
  c.codes.resize(c.codes.size() - kCodeDimension);
  CHECK_THAT(encode_contents(c).error().message, Contains("codes size"));
}

namespace {

// The version-1 file of `c`: version 2's sections plus the K x K uint16 edge counts.
std::string version1_bytes(const IndexContents& c, const std::vector<int>& distances) {
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  REQUIRE(sections.ok());
  std::vector<std::uint16_t> d(distances.begin(), distances.end());
  sections.value().push_back({static_cast<std::uint32_t>(SectionType::kTreeDistances),
                              std::string(reinterpret_cast<const char*>(d.data()), 2 * d.size())});
  Result<std::string> bytes = encode_index(sections.value(), 1);
  REQUIRE(bytes.ok());
  return bytes.value();
}

Result<IndexView> view_of(const std::string& bytes, Result<MappedIndex>& mapped) {
  mapped = MappedIndex::view(bytes.data(), bytes.size(), "v1.ptree", true);
  REQUIRE(mapped.ok());
  return IndexView::from(mapped.value());
}

}  // namespace

TEST_CASE("version-1 files are read, and their edge-count matrix must be the tree's", "[index]") {
  const IndexContents c = small_contents();
  const std::vector<int> d = c.tree.leaf_distances();
  Result<MappedIndex> mapped = Error{"unset"};
  {
    const std::string bytes = version1_bytes(c, d);
    Result<IndexView> v = view_of(bytes, mapped);
    REQUIRE(v.ok());
    CHECK(mapped.value().version() == 1);
    CHECK(v.value().tree().edges == c.tree.edges);
  }
  std::vector<int> wrong = d;
  const auto k = static_cast<std::size_t>(c.exemplars.size());
  wrong[1 * k + 2] += 2;  // still even, symmetric no more
  Result<IndexView> refused = view_of(version1_bytes(c, wrong), mapped);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().code == kIndexCorrupt);
  CHECK_THAT(refused.error().message,
             Contains("corrupt section tree_distances: row 1 differs from the tree"));
  // A version-1 file without its matrix is refused; a version-2 one needs none.
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  REQUIRE(sections.ok());
  const std::string no_matrix = encode_index(sections.value(), 1).value();
  Result<IndexView> missing = view_of(no_matrix, mapped);
  REQUIRE_FALSE(missing.ok());
  CHECK_THAT(missing.error().message, Contains("corrupt section tree_distances: missing"));
}

namespace {

// A caterpillar over k leaves, its longest leaf-to-leaf path k - 1 edges: a chain of inner nodes
// k .. 2k - 3, leaves 0 and 1 on the first, k - 2 and k - 1 on the last, one on each other.
UnrootedTree caterpillar(int k) {
  UnrootedTree t;
  t.leaf_count = k;
  t.node_count = 2 * k - 2;
  const int first = k, last = 2 * k - 3;
  for (int v = first; v < last; ++v) t.edges.push_back({v, v + 1});
  t.edges.push_back({0, first});
  t.edges.push_back({1, first});
  for (int leaf = 2; leaf < k - 2; ++leaf) t.edges.push_back({leaf, first + leaf - 1});
  t.edges.push_back({k - 2, last});
  t.edges.push_back({k - 1, last});
  return t;
}

}  // namespace

TEST_CASE("an index of 20,000 exemplars is written and read (no K x K section)", "[index]") {
  constexpr int kLeaves = 20000;  // above version 1's cap of 16384
  IndexContents c;
  c.metadata_json = "{}";
  c.clips = {ClipRecord{"many", "synthetic", 0, kLeaves, 30}};
  c.poses.assign(static_cast<std::size_t>(kLeaves) * kPoseFloats, 0.0f);
  for (int f = 0; f < kLeaves; ++f) {
    c.frame_cluster.push_back(f);  // every frame its own exemplar
    c.exemplars.push_back(f);
  }
  c.tree = caterpillar(kLeaves);
  REQUIRE(validate_tree(c.tree).ok());
  Result<std::vector<IndexSection>> sections = encode_contents(c);
  REQUIRE(sections.ok());
  Result<std::string> bytes = encode_index(sections.value());
  REQUIRE(bytes.ok());
  CHECK(bytes.value().size() < 4'500'000);  // poses (3.84 MB) and the tree; v1 would add 800 MB
  Result<MappedIndex> mapped =
      MappedIndex::view(bytes.value().data(), bytes.value().size(), "many.ptree", true);
  REQUIRE(mapped.ok());
  Result<IndexView> view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  CHECK(view.value().exemplar_count() == kLeaves);
  const TreePreorder preorder = tree_preorder(view.value().tree(), kLeaves);
  std::vector<std::int32_t> counts(2 * kLeaves - 2), path(counts.size());
  edge_counts_from(preorder, 0, counts.data(), path.data());
  const auto count = [&](int leaf) { return counts[preorder.position[leaf]]; };
  CHECK(count(0) == 0);
  CHECK(count(1) == 2);
  CHECK(count(kLeaves - 1) == kLeaves - 1);  // the longest path of a tree over K leaves
  CHECK(count(kLeaves / 2) == kLeaves / 2 + 1);
  // Against a plain breadth-first search, from a leaf in the middle, at every node.
  edge_counts_from(preorder, 777, counts.data(), path.data());
  const std::vector<int> bfs = view.value().tree().edge_counts_from(777);
  int differ = 0;
  for (int v = 0; v < 2 * kLeaves - 2; ++v) differ += counts[preorder.position[v]] != bfs[v];
  CHECK(differ == 0);
}

TEST_CASE("the exemplar limit: 16-bit edge counts hold trees of up to 65536 leaves", "[index]") {
  CHECK(kMaxIndexExemplars == 65536);
  CHECK(check_exemplar_count(65536).ok());
  const Status over = check_exemplar_count(65537);
  REQUIRE_FALSE(over.ok());
  CHECK_THAT(over.error().message, Contains("65537 exemplars, more than an index holds (65536"));
  IndexContents c = small_contents();
  c.exemplars.resize(65537);  // refused before anything is encoded
  c.tree.leaf_count = 65537;
  CHECK_THAT(encode_contents(c).error().message, Contains("65537 exemplars"));
}

TEST_CASE("KNN's lists survive the file, and lists that do not tile the frames are refused",
          "[index]") {
  IndexContents c = small_contents();  // 38 frames
  CodeLists& l = c.code_lists;
  l.frames = 38;
  l.centroids.assign(2 * kCodeDimension, 0.5f);
  l.list_start = {0, 2, 3};
  l.runs = {{0, 10}, {25, 13}, {10, 15}};
  l.nprobe = 1;
  l.min_candidates = 20;
  std::string bytes;
  Result<IndexView> good = view_of(c, bytes);
  REQUIRE(good.ok());
  const CodeListsView* v = good.value().code_lists();
  REQUIRE(v != nullptr);
  CHECK(v->list_count == 2);
  CHECK(v->run_count == 3);
  CHECK(v->nprobe == 1);
  CHECK(v->min_candidates == 20);
  CHECK(v->list_start[1] == 2);
  CHECK(v->runs[2].first == 10);
  CHECK(v->runs[2].count == 15);
  CHECK(v->centroids[200] == 0.5f);
  CHECK((reinterpret_cast<const char*>(v->centroids) - bytes.data()) % 64 == 0);  // in the file
  IndexContents bad = c;
  bad.code_lists.runs[1].count = 14;  // past the last frame
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: run 1"));
  bad = c;
  bad.code_lists.runs[2].first = 5;  // frames 5..9 twice
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: frame 5 is in two runs"));
  bad = c;
  bad.code_lists.runs[2].count = 14;  // frame 24 in no run
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: runs cover 37"));
  bad = c;
  bad.code_lists.centroids[7] = std::nanf("");
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: a centroid"));
  bad = c;
  bad.code_lists.list_start = {0, 3, 2};
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: list starts"));
  bad = c;
  bad.code_lists.nprobe = 3;
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section code_lists: nprobe"));
  bad = c;
  bad.code_lists.frames = 37;
  CHECK_THAT(encode_contents(bad).error().message, Contains("code lists"));
}

TEST_CASE("the codes' 8-bit copy survives the file, and a bound that does not hold is refused",
          "[index]") {
  IndexContents c = small_contents();  // 38 frames, codes (i % 97) / 97
  c.code_lists.frames = 38;
  c.code_lists.centroids.assign(2 * kCodeDimension, 0.5f);
  c.code_lists.list_start = {0, 2, 3};
  c.code_lists.runs = {{0, 10}, {25, 13}, {10, 15}};
  c.code_lists.nprobe = 1;
  QuantizedCodes& q = c.quantized_codes;
  q.frames = 38;
  q.offset.assign(kCodeDimension, 0.0f);
  q.step.assign(kCodeDimension, 1.0f / 255.0f);
  for (const CodeRun run : c.code_lists.runs) {  // in the lists' run order
    for (std::size_t i = run.first * std::size_t{kCodeDimension};
         i < (run.first + run.count) * std::size_t{kCodeDimension}; ++i)
      q.codes.push_back(static_cast<std::uint8_t>(std::lround(c.codes[i] * 255.0f)));
  }
  q.positions = {0, 23, 38};
  q.error_bound = 0.03f;  // each value within half a step (0.002), so at most 0.022 per code
  std::string bytes;
  Result<IndexView> good = view_of(c, bytes);
  REQUIRE(good.ok());
  const QuantizedCodesView* v = good.value().quantized_codes();
  REQUIRE(v != nullptr);
  CHECK(v->error_bound == 0.03f);
  CHECK(v->step[5] == 1.0f / 255.0f);
  CHECK(v->positions[1] == 23);
  // Position 12 is the third frame of the second run: frame 27.
  CHECK(v->codes[12 * kCodeDimension + 7] == std::lround(c.codes[27 * kCodeDimension + 7] * 255));
  IndexContents bad = c;
  bad.quantized_codes.codes[12 * kCodeDimension + 3] ^= 0x40;  // frame 27 moves by 0.25
  CHECK_THAT(refusal(bad, bytes),
             Contains("corrupt section quantized_codes: frame 27 is further from its code"));
  bad = c;
  bad.quantized_codes.positions = {0, 22, 38};
  CHECK_THAT(refusal(bad, bytes),
             Contains("corrupt section quantized_codes: list 1 does not start"));
  bad = c;
  bad.code_lists = CodeLists{};  // the copy is laid out by the lists
  CHECK_THAT(encode_contents(bad).error().message, Contains("quantized codes"));
  bad = c;
  bad.quantized_codes.step[9] = 0.0f;
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section quantized_codes: offset or step 9"));
  bad = c;
  bad.quantized_codes.offset[2] = std::nanf("");
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section quantized_codes: offset or step 2"));
  bad = c;
  bad.quantized_codes.error_bound = -1.0f;
  CHECK_THAT(refusal(bad, bytes), Contains("corrupt section quantized_codes: bad error bound"));
  bad = c;
  bad.quantized_codes.frames = 37;
  CHECK_THAT(encode_contents(bad).error().message, Contains("quantized codes"));
  bad = c;
  bad.codes.clear();  // a copy (and lists) of codes the index does not have
  CHECK_THAT(encode_contents(bad).error().message, Contains("without codes"));
}
