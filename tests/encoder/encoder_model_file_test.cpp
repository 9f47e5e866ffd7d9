// Model files: an exact round trip, and a clear refusal of foreign, truncated or damaged bytes.
#include <catch2/catch.hpp>

#include "encoder_test_data.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/model_file.h"
#include "test_support.h"

using namespace posetree;
using namespace posetree::encoder;
using Catch::Matchers::Contains;

namespace {

EncoderModel<float> small_model() {
  EncoderConfig c = test::tiny_config();
  c.input_dim = 48;
  return test::jittered_model<float>(c, 21);
}

std::string refusal(const std::string& bytes) {
  Result<EncoderModel<float>> m = deserialize_model(bytes, "m.bin");
  return m.ok() ? std::string("accepted") : m.error().message;
}

}  // namespace

TEST_CASE("a model survives a file round trip bit for bit, codes included", "[encoder][io]") {
  const EncoderModel<float> model = small_model();
  const std::string path = test::make_temp_dir("encoder-io") + "/model.bin";
  REQUIRE(write_model(path, model).ok());
  Result<EncoderModel<float>> back = read_model(path);
  REQUIRE(back.ok());
  CHECK(back.value().params == model.params);
  CHECK(back.value().input_mean == model.input_mean);
  CHECK(back.value().input_scale == model.input_scale);
  CHECK(back.value().config.segment == model.config.segment);
  const std::vector<float> poses = test::synthetic_motion(30, 48, 2);
  const std::vector<ClipSpan> clips = {{0, 30}};
  Result<std::vector<float>> a = encode_frames(model, poses.data(), 30, 48, clips);
  Result<std::vector<float>> b = encode_frames(back.value(), poses.data(), 30, 48, clips);
  REQUIRE((a.ok() && b.ok()));
  CHECK(a.value() == b.value());
}

TEST_CASE("the model file layout is little-endian with magic, version and sizes", "[encoder][io]") {
  const EncoderModel<float> model = small_model();
  const std::string bytes = serialize_model(model);
  CHECK(bytes.substr(0, 8) == "PTENCODR");
  CHECK(bytes.substr(8, 4) == std::string("\x01\x00\x00\x00", 4));
  CHECK(bytes.substr(12, 4) == std::string("\x30\x00\x00\x00", 4));  // input_dim 48
  const std::size_t expected = 8 + 4 + 6 * 4 + 8 + 4 + 4 * (48 + model.params.size()) + 8;
  CHECK(bytes.size() == expected);
}

TEST_CASE("bad model bytes are refused with the reason", "[encoder][io]") {
  const std::string good = serialize_model(small_model());
  CHECK(refusal(good) == "accepted");
  CHECK_THAT(refusal("PK\x03\x04junk"), Contains("m.bin: encoder model: not a posetree"));
  CHECK_THAT(refusal(good.substr(0, 10)), Contains("truncated header"));
  CHECK_THAT(refusal(good.substr(0, good.size() - 1)), Contains("(truncated)"));
  CHECK_THAT(refusal(good.substr(0, good.size() / 2)), Contains("(truncated)"));
  CHECK_THAT(refusal(good + "x"), Contains("(trailing bytes)"));
  std::string v2 = good;
  v2[8] = 2;
  CHECK_THAT(refusal(v2), Contains("format version 2 (this build reads version 1)"));
  std::string zero_hidden = good;
  zero_hidden[16] = 0;  // hidden = 0
  CHECK_THAT(refusal(zero_hidden), Contains("hidden = 0"));
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  CHECK_THAT(refusal(flipped), Contains("checksum mismatch"));
  CHECK_THAT(read_model("/nonexistent/model.bin").error().message,
             Contains("/nonexistent/model.bin"));
}
