// build_index as a library call: limits known when a stage ends are checked there.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "posetree/build/build_index.h"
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
