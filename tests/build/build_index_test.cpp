// build_index as a library call: limits known when a stage ends are checked there.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "posetree/build/build_index.h"
#include "posetree/format/index_contents.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

TEST_CASE("too many exemplars are refused when AP ends, before the tree stage runs", "[build]") {
  BuildOptions options;
  options.out = test::make_temp_dir("limit") + "/lib.ptree";
  options.preset = "quick";
  options.max_exemplars = 5;  // the sample clip's AP gives 20
  std::vector<std::string> lines;
  options.progress = [&](const std::string& line) { lines.push_back(line); };
  Result<BuildReport> built =
      build_index({test::source_path("data/cmu/bvh-daz/09_01.bvh")}, options);
  REQUIRE_FALSE(built.ok());
  CHECK_THAT(built.error().message, Contains("AP found 20 exemplars, more than the 5 allowed"));
  bool abstraction_done = false, tree_begun = false;
  for (const std::string& line : lines) {
    abstraction_done = abstraction_done || (line.rfind("[abstraction] ", 0) == 0 &&
                                            line.find("peak memory") != std::string::npos);
    tree_begun = tree_begun || line.rfind("[tree]", 0) == 0 || line.rfind("[encoder]", 0) == 0;
  }
  CHECK(abstraction_done);
  CHECK_FALSE(tree_begun);
  CHECK_FALSE(std::filesystem::exists(options.out));
}

namespace {

std::vector<std::string> sample_clips() {
  return {test::source_path("data/cmu/bvh-daz/09_01.bvh"),
          test::source_path("data/cmu/bvh-daz/07_01.bvh")};
}

BuildOptions quick(const std::string& dir, std::int64_t max_leaves) {
  BuildOptions o;
  o.out = dir + "/lib.ptree";
  o.cache = dir + "/cache";
  o.preset = "quick";
  o.epochs = 1;
  o.max_leaves = max_leaves;
  return o;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The metadata JSON of the index at `path`, deep-checked on the way.
std::string metadata_of(const std::string& path) {
  auto mapped = MappedIndex::open(path, true);
  REQUIRE(mapped.ok());
  Result<IndexView> view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  return std::string(view.value().metadata_json());
}

}  // namespace

TEST_CASE("a library under --max-leaves builds one level, as with no hierarchy", "[build]") {
  const std::string dir = test::make_temp_dir("under-cap");
  BuildOptions capped = quick(dir, 2000), never = quick(dir + "/never", 0);
  Result<BuildReport> a = build_index(sample_clips(), capped);
  Result<BuildReport> b = build_index(sample_clips(), never);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  CHECK(a.value().levels.size() == 1);
  CHECK(a.value().cache.count("hierarchy") == 0);
  auto ma = MappedIndex::open(capped.out, true), mb = MappedIndex::open(never.out, true);
  REQUIRE(ma.ok());
  REQUIRE(mb.ok());
  CHECK(ma.value().version() == 2);
  CHECK_FALSE(ma.value().has(SectionType::kHierarchy));
  // The second training in this process gives the first one's codes bit for bit, on every
  // instruction set (they once differed by rounding on the fast ones: README, "Instruction sets").
  for (SectionType t : {SectionType::kExemplars, SectionType::kFrameCluster, SectionType::kTree,
                        SectionType::kEncoder, SectionType::kCodes}) {
    INFO("section " << section_name(static_cast<std::uint32_t>(t)));
    CHECK((ma.value().section(t) == mb.value().section(t)));
  }
}

TEST_CASE("more exemplars than --max-leaves get levels, cached for the next run", "[build]") {
  const std::string dir = test::make_temp_dir("levels");
  BuildOptions o = quick(dir, 8);
  Result<BuildReport> first = build_index(sample_clips(), o);
  REQUIRE(first.ok());
  const std::vector<std::size_t>& levels = first.value().levels;
  REQUIRE(levels.size() >= 2);
  CHECK(levels.back() <= 8);
  CHECK(levels.back() >= 2);
  for (std::size_t k = 1; k < levels.size(); ++k) CHECK(levels[k] < levels[k - 1]);
  CHECK(first.value().cache.at("hierarchy") == "computed");
  CHECK(first.value().stages.count("tree") == 0);
  const std::string written = bytes_of(o.out);
  Result<BuildReport> again = build_index(sample_clips(), o);
  REQUIRE(again.ok());
  CHECK(again.value().cache.at("hierarchy") == "cached");
  CHECK(bytes_of(o.out) == written);
  auto mapped = MappedIndex::open(o.out, true);
  REQUIRE(mapped.ok());
  Result<IndexView> view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  CHECK(view.value().levels().size() + 1 == levels.size());
  CHECK(view.value().tree().leaf_count == static_cast<int>(levels.back()));
}

TEST_CASE("an import's poses.npy and clips.csv build the index the motion files build", "[build]") {
  const std::string dir = test::make_temp_dir("from-poses");
  Result<ImportReport> imported = import_motions(sample_clips(), ImportOptions{});
  REQUIRE(imported.ok());
  REQUIRE(write_pose_set(imported.value().poses, dir + "/poses.npy", dir + "/clips.csv").ok());
  BuildOptions from_files = quick(dir + "/files", 2000), from_poses = quick(dir, 2000);
  from_poses.poses = dir + "/poses.npy";
  from_poses.clips = dir + "/clips.csv";
  Result<BuildReport> a = build_index(sample_clips(), from_files);
  Result<BuildReport> b = build_index({}, from_poses);
  REQUIRE(a.ok());
  REQUIRE(b.ok());
  auto ma = MappedIndex::open(a.value().out, true), mb = MappedIndex::open(b.value().out, true);
  REQUIRE(ma.ok());
  REQUIRE(mb.ok());
  REQUIRE(ma.value().sections().size() == mb.value().sections().size());
  for (const SectionEntry& s : ma.value().sections()) {
    const auto t = static_cast<SectionType>(s.type);
    INFO("section " << section_name(s.type));
    CHECK((ma.value().section(t) == mb.value().section(t)));
  }
  CHECK_THAT(build_index(sample_clips(), from_poses).error().message, Contains("not both"));
}

TEST_CASE(
    "the build id follows the contents: the same inputs keep it, tags or parameters change it",
    "[build]") {
  const std::string dir = test::make_temp_dir("build-id");
  const auto id_of = [](const BuildOptions& o) {
    REQUIRE(build_index(sample_clips(), o).ok());
    const std::string metadata = metadata_of(o.out);
    const std::size_t at = metadata.find("\"build_id\":\"");
    REQUIRE(at != std::string::npos);
    return metadata.substr(at + 12, metadata.find('"', at + 12) - at - 12);
  };
  BuildOptions plain = quick(dir, 2000);
  const std::string first = id_of(plain);
  CHECK(first.size() == 48);
  CHECK(id_of(plain) == first);  // rebuilt from the stage cache: the same file, the same id
  BuildOptions tagged = plain;
  tagged.out = dir + "/tagged.ptree";
  tagged.clip_tags = dir + "/tags.csv";
  std::ofstream(tagged.clip_tags) << "09_01,walk\n07_01,run\n";
  CHECK(id_of(tagged) != first);  // same poses, codes and tree; other tags
  BuildOptions fewer_leaves = quick(dir, 8);
  fewer_leaves.out = dir + "/levels.ptree";
  CHECK(id_of(fewer_leaves) != first);
}

TEST_CASE(
    "rig noise trains an encoder of its own, cached apart, and is refused where it cannot act",
    "[build]") {
  const std::string dir = test::make_temp_dir("rig-noise");
  BuildOptions plain = quick(dir, 2000);
  Result<BuildReport> first = build_index(sample_clips(), plain);
  REQUIRE(first.ok());
  CHECK(first.value().cache.at("encoder") == "trained");
  const std::string plain_bytes = bytes_of(plain.out);
  BuildOptions noisy = plain;
  noisy.out = dir + "/noisy.ptree";
  noisy.augmentation.rest_degrees = 5;
  noisy.augmentation.bone_length = 0.05;
  Result<BuildReport> second = build_index(sample_clips(), noisy);
  REQUIRE(second.ok());
  CHECK(second.value().cache.at("encoder") == "trained");     // not the plain model's cache entry
  CHECK(second.value().cache.at("abstraction") == "cached");  // the stages before it are shared
  const std::string noisy_bytes = bytes_of(noisy.out);
  CHECK(noisy_bytes != plain_bytes);
  Result<BuildReport> again = build_index(sample_clips(), noisy);
  REQUIRE(again.ok());
  CHECK(again.value().cache.at("encoder") == "cached");
  CHECK(bytes_of(noisy.out) == noisy_bytes);
  CHECK_THAT(metadata_of(noisy.out), Contains("\"augment_rest\":5.0"));

  BuildOptions wide = noisy;
  wide.augmentation.rest_degrees = 50;
  Result<BuildReport> refused = build_index(sample_clips(), wide);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error().message, Contains("--augment-rest"));
  BuildOptions given = noisy;
  given.model = dir + "/any.bin";
  refused = build_index(sample_clips(), given);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error().message, Contains("with --model it is given"));
}
