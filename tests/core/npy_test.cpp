#include <catch2/catch.hpp>

#include "posetree/core/npy.h"
#include "test_support.h"

using namespace posetree;
using Catch::Matchers::Contains;

TEST_CASE("npy round trip with numpy's header layout", "[npy]") {
  const std::vector<float> data = {1.5f, -2.0f, 3.25f, 0.0f, 7.0f, -0.5f};
  const std::string bytes = encode_npy_f32({2, 1, 3}, data.data());
  CHECK(bytes.compare(0, 6, "\x93NUMPY") == 0);
  const std::size_t header_len =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  CHECK((10 + header_len) % 64 == 0);
  CHECK(bytes.substr(10, header_len)
            .find("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 1, 3), }") == 0);
  CHECK(bytes.size() == 10 + header_len + data.size() * 4);
  Result<NpyArray<float>> back = decode_npy_f32(bytes, "x.npy");
  REQUIRE(back.ok());
  CHECK(back.value().shape == std::vector<std::int64_t>{2, 1, 3});
  CHECK(back.value().data == data);

  const std::vector<std::int64_t> ints = {5, -1, 1LL << 40};
  Result<NpyArray<std::int64_t>> one_d = decode_npy_i64(encode_npy_i64({3}, ints.data()), "i.npy");
  REQUIRE(one_d.ok());
  CHECK(one_d.value().data == ints);
  CHECK(encode_npy_i64({3}, ints.data()).find("'shape': (3,), }") != std::string::npos);
}

TEST_CASE("npy decoding refuses what it cannot read exactly", "[npy]") {
  const std::vector<float> data(12, 1.0f);
  const std::string good = encode_npy_f32({4, 3}, data.data());
  CHECK_THAT(decode_npy_f32("PK\x03\x04 not npy", "a.npy").error().message,
             Contains("a.npy: not a .npy file"));
  CHECK_THAT(decode_npy_f32(good.substr(0, good.size() - 4), "a.npy").error().message,
             Contains("(truncated)"));
  CHECK_THAT(decode_npy_f32(good + "xx", "a.npy").error().message, Contains("(trailing bytes)"));
  CHECK_THAT(decode_npy_i64(good, "a.npy").error().message,
             Contains("dtype is '<f4', expected '<i8'"));
  std::string fortran = good;
  fortran.replace(fortran.find("False"), 5, "True ");
  CHECK_THAT(decode_npy_f32(fortran, "a.npy").error().message, Contains("Fortran order"));
  std::string huge = good;
  huge.replace(huge.find("(4, 3)"), 6, "(9999999999999, 3)");
  CHECK_THAT(decode_npy_f32(huge, "a.npy").error().message, Contains("a.npy"));
  CHECK_THAT(decode_npy_f32(good.substr(0, 9), "a.npy").error().message, Contains("a.npy"));
}
