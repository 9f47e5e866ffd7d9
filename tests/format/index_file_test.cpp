#include <catch2/catch.hpp>

#include <cstring>

#include "posetree/core/crc32.h"
#include "posetree/format/index_file.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

std::vector<IndexSection> sample_sections() {
  std::string poses(3 * 192, '\0');
  for (std::size_t i = 0; i < poses.size(); ++i) poses[i] = static_cast<char>(i * 7);
  return {{static_cast<std::uint32_t>(SectionType::kMetadata), R"({"fps": 30})"},
          {static_cast<std::uint32_t>(SectionType::kPoses), poses},
          {static_cast<std::uint32_t>(SectionType::kExemplars), std::string(16, '\x01')},
          {static_cast<std::uint32_t>(SectionType::kCodes), std::string()}};
}

std::string encoded() {
  Result<std::string> bytes = encode_index(sample_sections());
  REQUIRE(bytes.ok());
  return bytes.value();
}

void put32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>(v >> (8 * i));
}

// Recomputes the table and header checksums after a deliberate edit, to reach later checks.
void reseal(std::string& s, std::uint32_t sections) {
  put32(s, 28, crc32(s.data() + 64, 32 * sections));
  put32(s, 32, 0);
  put32(s, 32, crc32(s.data(), 64));
}

int open_error(const std::string& bytes, bool deep, std::string* message = nullptr) {
  Result<MappedIndex> index = MappedIndex::view(bytes.data(), bytes.size(), "lib.ptree", deep);
  REQUIRE_FALSE(index.ok());
  if (message) *message = index.error().message;
  CHECK_THAT(index.error().message, Contains("lib.ptree"));
  return index.error().code;
}

}  // namespace

TEST_CASE("CRC-32 matches zlib's check value", "[index]") {
  CHECK(crc32("123456789", 9) == 0xCBF43926u);
  CHECK(crc32("", 0) == 0u);
  CHECK(crc32("6789", 4, crc32("12345", 5)) == 0xCBF43926u);
}

TEST_CASE("index files round trip, sections aligned", "[index]") {
  const std::string path = test::write_temp_file("lib.ptree", "old contents");
  REQUIRE(write_index_file(path, sample_sections()).ok());
  Result<MappedIndex> index = MappedIndex::open(path, true);
  REQUIRE(index.ok());
  const MappedIndex& m = index.value();
  CHECK(m.version() == kIndexOneLevelFormatVersion);  // no hierarchy section: version 2
  REQUIRE(m.sections().size() == 4);
  for (const SectionEntry& s : m.sections()) CHECK(s.offset % 64 == 0);
  CHECK(m.section(SectionType::kMetadata) == R"({"fps": 30})");
  CHECK(m.section(SectionType::kPoses) == sample_sections()[1].bytes);
  CHECK(m.section(SectionType::kCodes).empty());
  CHECK(m.has(SectionType::kCodes));
  CHECK_FALSE(m.has(SectionType::kTree));
  CHECK(m.file_size() == encoded().size());
  IndexSection twice = sample_sections()[0];
  CHECK_THAT(encode_index({twice, twice}).error().message, Contains("given twice"));
}

TEST_CASE("index reader: not an index, newer format, wrong magic", "[index]") {
  CHECK(open_error("PK\x03\x04 this is a zip file, not ours", false) == kIndexNotAnIndex);
  CHECK(open_error("", false) == kIndexNotAnIndex);
  std::string future = encoded();
  put32(future, 8, kIndexFormatVersion + 1);
  reseal(future, 4);
  std::string message;
  CHECK(open_error(future, false, &message) == kIndexNewerFormat);
  CHECK_THAT(message, Contains("newer than this reader's"));
  std::string magic = encoded();
  magic[3] = 'X';
  CHECK(open_error(magic, false) == kIndexNotAnIndex);
}

TEST_CASE("index reader: truncation at every point is refused as truncated", "[index]") {
  const std::string full = encoded();
  for (std::size_t cut = 1; cut < full.size(); cut += (cut < 80 ? 1 : 13)) {
    INFO("cut at " << cut);
    CHECK(open_error(full.substr(0, cut), false) == kIndexTruncated);
  }
  CHECK(open_error(full + "x", false) == kIndexCorrupt);
}

TEST_CASE("index reader: a flipped byte anywhere is found", "[index]") {
  const std::string full = encoded();
  Result<MappedIndex> clean = MappedIndex::view(full.data(), full.size(), "lib.ptree", true);
  REQUIRE(clean.ok());
  // Inside each section: the cheap check passes, the deep check names the section.
  for (const SectionEntry& s : clean.value().sections()) {
    if (s.size == 0) continue;
    std::string bad = full;
    bad[s.offset + s.size / 2] ^= 0x20;
    CHECK(MappedIndex::view(bad.data(), bad.size(), "lib.ptree", false).ok());
    std::string message;
    CHECK(open_error(bad, true, &message) == kIndexCorrupt);
    CHECK_THAT(message, Contains("corrupt section " + std::string(section_name(s.type))));
  }
  // In the header and the table: found by the cheap check.
  for (std::size_t at : {9, 17, 25, 40, 64 + 3, 64 + 32 + 9, 64 + 96 + 17}) {
    std::string bad = full;
    bad[at] ^= 0x01;
    INFO("byte " << at);
    const int code = open_error(bad, false);
    CHECK((code == kIndexCorrupt || code == kIndexTruncated || code == kIndexNewerFormat));
  }
}

TEST_CASE("index reader: offsets and sizes past the end, overlaps, misalignment", "[index]") {
  const std::string full = encoded();
  const std::size_t poses_entry = 64 + 32;  // the second section
  const auto edited = [&](std::size_t field, std::uint64_t value) {
    std::string s = full;
    for (int i = 0; i < 8; ++i) s[poses_entry + field + i] = static_cast<char>(value >> (8 * i));
    reseal(s, 4);
    std::string message;
    CHECK(open_error(s, false, &message) == kIndexCorrupt);
    return message;
  };
  CHECK_THAT(edited(16, full.size()), Contains("corrupt section poses: passes the end"));
  CHECK_THAT(edited(16, ~std::uint64_t{0}), Contains("passes the end"));
  CHECK_THAT(edited(8, std::uint64_t{1} << 62), Contains("passes the end"));
  CHECK_THAT(edited(8, 256 + 1), Contains("bad offset"));
  CHECK_THAT(edited(8, 192), Contains("overlaps section metadata"));
  std::string count = full;
  put32(count, 24, 1000);
  reseal(count, 4);
  CHECK(open_error(count, false) == kIndexCorrupt);
}

TEST_CASE("index files on disk: missing, empty, directory", "[index]") {
  CHECK(MappedIndex::open("/nonexistent/lib.ptree", false).error().code == kIndexIo);
  CHECK(MappedIndex::open(test::write_temp_file("empty.ptree", ""), false).error().code ==
        kIndexNotAnIndex);
  CHECK(MappedIndex::open(test::make_temp_dir("dir.ptree"), false).error().code == kIndexIo);
}
