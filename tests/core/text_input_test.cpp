#include <catch2/catch.hpp>

#include "posetree/core/text_input.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

TEST_CASE("numbers as motion files write them", "[text]") {
  CHECK(parse_finite("1e-015", "f", 1).value() == 1e-15);
  CHECK(parse_finite("+3", "f", 1).value() == 3.0);
  CHECK(parse_finite(".0083333", "f", 1).value() == 0.0083333);
  CHECK(parse_finite("-0.0", "f", 1).value() == 0.0);
  CHECK_THAT(parse_finite("nan", "f.bvh", 7).error().message,
             Contains("f.bvh:7: NaN or infinite value: 'nan'"));
  CHECK_THAT(parse_finite("-inf", "f.bvh", 7).error().message, Contains("NaN or infinite"));
  CHECK_THAT(parse_finite("1e999", "f.bvh", 7).error().message, Contains("out of range"));
  CHECK_THAT(parse_finite("1.2.3", "f.bvh", 2).error().message,
             Contains("f.bvh:2: not a number: '1.2.3'"));
  CHECK_THAT(parse_finite("", "f.bvh", 2).error().message, Contains("not a number"));
  CHECK(parse_count("42", 100, "f", 1).value() == 42);
  CHECK_THAT(parse_count("101", 100, "f", 1).error().message, Contains("absurd"));
  CHECK_THAT(parse_count("99999999999999999999", 100, "f", 1).error().message, Contains("absurd"));
  CHECK_THAT(parse_count("-1", 100, "f", 1).error().message, Contains("negative"));
  CHECK_THAT(parse_count("4.5", 100, "f", 1).error().message, Contains("not a whole number"));
}

TEST_CASE("lines and tokens", "[text]") {
  LineReader lines("a b\r\n\n  c,d\te  # x\n");
  std::string_view line;
  std::vector<std::string_view> tokens;
  REQUIRE(lines.next(line));
  CHECK(line == "a b");
  REQUIRE(lines.next(line));
  CHECK(line.empty());
  REQUIRE(lines.next(line));
  CHECK(lines.number() == 3);
  split_tokens(strip_comment(line), tokens);
  CHECK(tokens == std::vector<std::string_view>{"c", "d", "e"});
  CHECK_FALSE(lines.next(line));
}

TEST_CASE("text files: missing, binary, oversized", "[text]") {
  CHECK_THAT(read_text_file("/nonexistent/x.bvh").error().message,
             Contains("/nonexistent/x.bvh: cannot open"));
  const std::string binary = test::write_temp_file("binary.bvh", std::string("HIER\nAR\0CHY", 11));
  CHECK_THAT(read_text_file(binary).error().message, Contains("binary.bvh:2: binary data"));
  const std::string big = test::write_temp_file("big.bvh", std::string(100, 'x'));
  CHECK_THAT(read_text_file(big, 99).error().message, Contains("more than the limit of 99"));
}
