// Every released format version keeps a committed golden index that the reader must open.
#include <catch2/catch.hpp>

#include <cstring>
#include <fstream>
#include <iterator>

#include "posetree/core/crc32.h"
#include "posetree/format/index_contents.h"
#include "test_support.h"

using namespace posetree;

TEST_CASE("the golden index of format version 1 opens and holds what it held", "[index][golden]") {
  // Made by: posetree-build index data/cmu/bvh-daz/09_01.bvh --model tiny.bin (a 4-unit encoder).
  Result<MappedIndex> m =
      MappedIndex::open(test::source_path("tests/fixtures/golden-v1.ptree"), true);
  REQUIRE(m.ok());
  CHECK(m.value().version() == 1);
  CHECK(m.value().file_size() == 1653824);
  Result<IndexView> v = IndexView::from(m.value());
  REQUIRE(v.ok());
  CHECK(v.value().frame_count() == 38);
  REQUIRE(v.value().clips().size() == 1);
  CHECK(v.value().clips()[0].name == "09_01");
  CHECK(v.value().clips()[0].fps == 30);
  CHECK(v.value().exemplar_count() == 20);
  CHECK(v.value().tree().leaf_count == 20);
  CHECK(v.value().has_codes());
  CHECK(v.value().encoder().substr(0, 8) == "PTENCODR");
  CHECK(v.value().pose(0)[0] == 0.0f);  // the root of every pose sits at the origin
  // Version 1 stored the K x K leaf edge counts; they are the tree's (what readers now compute).
  const std::string_view matrix = m.value().section(SectionType::kTreeDistances);
  REQUIRE(matrix.size() == 2 * 20 * 20);
  int differ = 0;
  for (int a = 0; a < 20; ++a) {
    const std::vector<int> bfs = v.value().tree().edge_counts_from(a);
    for (int b = 0; b < 20; ++b) {
      std::uint16_t stored = 0;
      std::memcpy(&stored, matrix.data() + 2 * (a * 20 + b), 2);
      differ += stored != bfs[b];
    }
  }
  CHECK(differ == 0);
}

TEST_CASE("the golden index of format version 2 holds exactly what it held", "[index][golden]") {
  // Made by: posetree-build index data/cmu/bvh-daz/09_01.bvh --model tiny.bin, where tiny.bin is
  // golden-v1.ptree's encoder section: the same clip, parameters and encoder as the v1 file.
  const std::string path = test::source_path("tests/fixtures/golden-v2.ptree");
  Result<MappedIndex> m = MappedIndex::open(path, true);
  REQUIRE(m.ok());
  CHECK(m.value().version() == 2);
  CHECK(m.value().file_size() == 1652928);
  struct Expected {
    SectionType type;
    std::uint64_t offset, size;
    std::uint32_t crc;
  };
  const Expected expected[] = {{SectionType::kMetadata, 320, 318, 0x2e69ea59},
                               {SectionType::kClips, 640, 87, 0x82b995ca},
                               {SectionType::kPoses, 768, 7296, 0x6e0ce86a},
                               {SectionType::kFrameCluster, 8064, 152, 0x358c235e},
                               {SectionType::kExemplars, 8256, 160, 0xb141d33f},
                               {SectionType::kTree, 8448, 312, 0xddd0181e},
                               {SectionType::kCodes, 8768, 19456, 0x16410bcb},
                               {SectionType::kEncoder, 28224, 1624696, 0x8ce6036e}};
  REQUIRE(m.value().sections().size() == std::size(expected));  // no tree_distances
  for (std::size_t i = 0; i < std::size(expected); ++i) {
    const SectionEntry& s = m.value().sections()[i];
    INFO("section " << i);
    CHECK(s.type == static_cast<std::uint32_t>(expected[i].type));
    CHECK(s.offset == expected[i].offset);
    CHECK(s.size == expected[i].size);
    CHECK(s.crc == expected[i].crc);
  }
  Result<IndexView> v = IndexView::from(m.value());
  REQUIRE(v.ok());
  CHECK(v.value().frame_count() == 38);
  REQUIRE(v.value().clips().size() == 1);
  CHECK(v.value().clips()[0].name == "09_01");
  CHECK(v.value().clips()[0].source == "data/cmu/bvh-daz/09_01.bvh");
  CHECK(v.value().exemplar_count() == 20);
  CHECK(v.value().exemplar_frame(0) == 0);
  CHECK(v.value().tree().node_count == 38);
  CHECK(v.value().has_codes());
  CHECK(v.value().metadata_json().find(R"("ap":"dense")") != std::string_view::npos);

  // Everything but the metadata and the clip's source path is byte for byte the v1 file's, and
  // the tree's edge counts are v1's stored matrix.
  Result<MappedIndex> v1 =
      MappedIndex::open(test::source_path("tests/fixtures/golden-v1.ptree"), true);
  REQUIRE(v1.ok());
  for (SectionType t : {SectionType::kPoses, SectionType::kFrameCluster, SectionType::kExemplars,
                        SectionType::kTree, SectionType::kCodes, SectionType::kEncoder}) {
    CHECK(m.value().section(t) == v1.value().section(t));
  }
  const std::string_view matrix = v1.value().section(SectionType::kTreeDistances);
  int differ = 0;
  for (int a = 0; a < 20; ++a) {
    const std::vector<int> bfs = v.value().tree().edge_counts_from(a);
    for (int b = 0; b < 20; ++b) {
      std::uint16_t stored = 0;
      std::memcpy(&stored, matrix.data() + 2 * (a * 20 + b), 2);
      differ += stored != bfs[b];
    }
  }
  CHECK(differ == 0);
}

TEST_CASE("the golden v2 file marked version 4 is refused as newer", "[index][golden]") {
  const std::string path = test::source_path("tests/fixtures/golden-v2.ptree");
  std::ifstream in(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(bytes.size() == 1652928);
  bytes[8] = 4;  // version, little-endian u32
  std::memset(bytes.data() + 32, 0, 4);
  const std::uint32_t crc = crc32(bytes.data(), kIndexHeaderSize);
  std::memcpy(bytes.data() + 32, &crc, 4);  // resealed: only the version is wrong
  Result<MappedIndex> future = MappedIndex::view(bytes.data(), bytes.size(), "v4.ptree", true);
  REQUIRE_FALSE(future.ok());
  CHECK(future.error().code == kIndexNewerFormat);
  CHECK(future.error().message.find("index format version 4 is newer than this reader's (3)") !=
        std::string::npos);
}

TEST_CASE("the golden index of format version 3 holds v2's clustering with a level above it",
          "[index][golden]") {
  // Made by: posetree-build index data/cmu/bvh-daz/09_01.bvh --preset quick --model tiny.bin
  // --max-leaves 4, tiny.bin being golden-v2.ptree's encoder section: 20 exemplars, 4 above.
  const std::string path = test::source_path("tests/fixtures/golden-v3.ptree");
  Result<MappedIndex> m = MappedIndex::open(path, true);
  REQUIRE(m.ok());
  CHECK(m.value().version() == 3);
  CHECK(m.value().file_size() == 1653312);
  // The frames' clustering, codes and encoder are the v2 file's, byte for byte (same CRCs).
  const std::pair<SectionType, std::uint32_t> same[] = {
      {SectionType::kPoses, 0x6e0ce86a},     {SectionType::kFrameCluster, 0x358c235e},
      {SectionType::kExemplars, 0xb141d33f}, {SectionType::kCodes, 0x16410bcb},
      {SectionType::kEncoder, 0x8ce6036e},   {SectionType::kTree, 0xfd3163e4},
      {SectionType::kHierarchy, 0xf2f6783e}};
  for (const auto& [type, crc] : same) {
    bool found = false;
    for (const SectionEntry& s : m.value().sections()) {
      if (s.type != static_cast<std::uint32_t>(type)) continue;
      found = true;
      CHECK(s.crc == crc);
    }
    CHECK(found);
  }
  Result<IndexView> v = IndexView::from(m.value());
  REQUIRE(v.ok());
  CHECK(v.value().exemplar_count() == 20);
  REQUIRE(v.value().levels().size() == 1);
  const HierarchyLevelView& top = v.value().levels()[0];
  CHECK(top.count == 4);
  CHECK(top.below_count == 20);
  std::int64_t members = 0;
  for (std::int64_t j = 0; j < top.count; ++j) {
    members += top.member_count(j);
    if (top.member_count(j) >= 2) CHECK(validate_tree(top.group_tree(j)).ok());
  }
  CHECK(members == 20);
  CHECK(v.value().tree().leaf_count == 4);
  CHECK(v.value().tree().node_count == 6);
}
