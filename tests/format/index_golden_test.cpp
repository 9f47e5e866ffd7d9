// Every released format version keeps a committed golden index that the reader must open.
#include <catch2/catch.hpp>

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
  CHECK(v.value().tree_distance(0, 0) == 0);
}
