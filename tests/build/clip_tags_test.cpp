// --clip-tags: the CSV's errors name file and line; the section round-trips and a damaged one is
// refused naming what is wrong.
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree/build/clip_tags_file.h"
#include "posetree/format/clip_tags.h"
#include "test_support.h"

namespace {

std::vector<posetree::ClipRecord> three_clips() {
  return {{"01_01", "a.bvh", 0, 10, 30.0},
          {"02_01", "b.bvh", 10, 10, 30.0},
          {"03_01", "c.bvh", 20, 10, 30.0}};
}

std::string parse_error(const std::string& csv) {
  auto tags = posetree::parse_clip_tags_csv(csv, "tags.csv", three_clips());
  REQUIRE_FALSE(tags.ok());
  return tags.error().message;
}

}  // namespace

TEST_CASE("clip tags CSV: tags per clip, sorted, shared names, header and comments skipped") {
  const std::string csv =
      "clip,tags\n# shoot notes\n01_01, walk ,actor:ana,day1\n\n\"03_01\",run,actor:ana,NG\n";
  auto tags = posetree::parse_clip_tags_csv(csv, "tags.csv", three_clips());
  REQUIRE(tags.ok());
  const posetree::ClipTags& t = tags.value();
  CHECK(t.names == std::vector<std::string>{"NG", "actor:ana", "day1", "run", "walk"});
  REQUIRE(t.of_clip.size() == 3);
  CHECK(t.of_clip[0] == std::vector<std::uint32_t>{1, 2, 4});
  CHECK(t.of_clip[1].empty());
  CHECK(t.of_clip[2] == std::vector<std::uint32_t>{0, 1, 3});
}

TEST_CASE("clip tags CSV: errors name the file, the line and what is wrong") {
  CHECK(parse_error("01_01,walk\n99_01,run\n") ==
        "tags.csv:2: clip '99_01' is not in the index (3 clips)");
  CHECK(parse_error("01_01,walk\n\n01_01,run\n") ==
        "tags.csv:3: clip '01_01' is listed twice (first on line 1)");
  CHECK(parse_error("02_01,walk,,run\n") == "tags.csv:1: tag 2 of clip '02_01' is empty");
  CHECK(parse_error("02_01,\"walk\n") == "tags.csv:1: unclosed quote");
  CHECK(parse_error("02_01," + std::string(300, 'x') + "\n") ==
        "tags.csv:1: tag 1 of clip '02_01' is longer than 256 bytes");
  CHECK(parse_error("02_01,a\tb\x01\n") ==
        "tags.csv:1: tag 1 of clip '02_01' holds a control character");
  // "clip" is a header only on the first line.
  CHECK(parse_error("01_01,walk\nclip,run\n") ==
        "tags.csv:2: clip 'clip' is not in the index (3 clips)");
  const auto missing = posetree::read_clip_tags_csv("/nonexistent/tags.csv", three_clips());
  REQUIRE_FALSE(missing.ok());
  CHECK(missing.error().message.find("/nonexistent/tags.csv") != std::string::npos);
}

TEST_CASE("clip tags section round-trips and refuses damaged bytes") {
  auto parsed =
      posetree::parse_clip_tags_csv("01_01,walk,day1\n03_01,run\n", "tags.csv", three_clips());
  REQUIRE(parsed.ok());
  const std::string bytes = posetree::encode_clip_tags(parsed.value());
  auto view = posetree::view_clip_tags(bytes, 3);
  REQUIRE(view.ok());
  const posetree::ClipTagsView& v = view.value();
  REQUIRE(v.names.size() == 3);
  CHECK(v.find("run") == 1);
  CHECK(v.find("sprint") == -1);
  CHECK(v.tag_count(0) == 2);
  CHECK(v.tag_count(1) == 0);
  CHECK(v.names[v.tags_of(2)[0]] == "run");

  CHECK(posetree::view_clip_tags(bytes, 4).error().message == "made for 3 clips, not 4");
  CHECK(posetree::view_clip_tags(bytes.substr(0, bytes.size() - 1), 3)
            .error()
            .message.find("size is not") == 0);
  std::string unsorted = bytes;  // names "day1", "run", "walk": make the first sort last
  unsorted[bytes.size() - 11] = 'z';
  CHECK(posetree::view_clip_tags(unsorted, 3).error().message == "tag 1 is not after tag 0");
  std::string bad_index = bytes;  // the last pair (clip 2's "run") pointing past the names
  const std::size_t last_pair = bytes.size() - 11 - 4;
  bad_index[last_pair] = 9;
  CHECK(posetree::view_clip_tags(bad_index, 3).error().message ==
        "clip 2's tags are not increasing tag indices");
}
