// Inference: one code per frame, clips kept apart, stretches coded like clips, bad input refused.
#include <catch2/catch.hpp>

#include <cmath>

#include "encoder_test_data.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/forward.h"

using namespace posetree;
using namespace posetree::encoder;
using Catch::Matchers::Contains;

namespace {

EncoderModel<float> model48() {
  EncoderConfig c;
  c.hidden = 16;
  c.code_dim = 128;
  c.decoder_width = 8;
  c.context = 30;
  c.segment = 40;
  return test::jittered_model<float>(c, 5);
}

}  // namespace

TEST_CASE("clips are cut into runs that cover each frame once and stay inside the clip",
          "[encoder][segments]") {
  const std::vector<ClipSpan> clips = {{0, 100}, {100, 7}, {107, 45}};
  for (int phase : {0, 3, 9}) {
    const std::vector<Segment> segs = cut_segments(clips, 10, 4, {phase, phase, phase});
    std::vector<int> coded(152, 0);
    for (const Segment& s : segs) {
      const ClipSpan& c = clips[s.clip];
      CHECK(s.input_begin == std::max(c.first, s.code_begin - 4));
      CHECK(s.input_end == std::min(c.first + c.count, s.code_end + 4));
      CHECK(s.code_end - s.code_begin <= 10);
      for (std::int64_t f = s.code_begin; f < s.code_end; ++f) coded[f] += 1;
    }
    CHECK(std::count(coded.begin(), coded.end(), 1) == 152);
    // A phase moves the first cut: the first run of clip 0 then codes 10 - phase frames.
    CHECK(segs[0].code_end == (phase == 0 ? 10 : 10 - phase));
  }
}

TEST_CASE("every frame gets a code that depends on its own clip only", "[encoder][codes]") {
  const EncoderModel<float> model = model48();
  std::vector<float> poses = test::synthetic_motion(170, 48, 1);
  const std::vector<ClipSpan> clips = {{0, 100}, {100, 70}};
  Result<std::vector<float>> a = encode_frames(model, poses.data(), 170, 48, clips);
  REQUIRE(a.ok());
  REQUIRE(a.value().size() == 170u * 128);
  for (float v : a.value()) REQUIRE((std::isfinite(v) && std::abs(v) < 1));
  // Change clip 1 only: clip 0's codes stay identical, clip 1's change.
  for (std::size_t k = 100 * 48; k < poses.size(); ++k) poses[k] *= 1.5f;
  Result<std::vector<float>> b = encode_frames(model, poses.data(), 170, 48, clips);
  REQUIRE(b.ok());
  CHECK(std::equal(a.value().begin(), a.value().begin() + 100 * 128, b.value().begin()));
  CHECK(a.value()[150 * 128] != b.value()[150 * 128]);
  // One thread gives the same codes as two.
  Result<std::vector<float>> one = encode_frames(model, poses.data(), 170, 48, clips, 1);
  REQUIRE(one.ok());
  for (std::size_t k = 0; k < one.value().size(); ++k) {
    REQUIRE(one.value()[k] == Approx(b.value()[k]).margin(1e-6));
  }
}

TEST_CASE("a stretch is coded as a clip of its own, in float as in double", "[encoder][codes]") {
  const EncoderModel<float> model = model48();
  const std::vector<float> poses = test::synthetic_motion(61, 48, 4);
  EncodeWorkspace tape;
  std::vector<float> codes(61 * 128);
  REQUIRE(encode_stretch(model, poses.data(), 61, codes.data(), tape).ok());
  Result<std::vector<float>> as_clip = encode_frames(model, poses.data(), 61, 48, {{0, 61}});
  REQUIRE(as_clip.ok());
  for (std::size_t k = 0; k < codes.size(); ++k) {
    REQUIRE(codes[k] == Approx(as_clip.value()[k]).margin(1e-6));
  }
  // The double-precision forward pass (what the gradient check exercises) agrees.
  const EncoderModel<double> dmodel = cast_model<double>(model);
  ForwardTape<double> dtape;
  load_batch(dmodel, {poses.data()}, {61}, dtape);  // first run: codes 0..39, reads 0..60
  run_encoder(dmodel, dtape);
  for (int t = 0; t < 40; ++t) {
    for (int c = 0; c < 128; c += 17) {
      REQUIRE(codes[t * 128 + c] == Approx(dtape.z(c, t)).margin(1e-4));
    }
  }
}

TEST_CASE("inference refuses poses it cannot code", "[encoder][codes]") {
  const EncoderModel<float> model = model48();
  std::vector<float> poses = test::synthetic_motion(20, 48, 1);
  CHECK_THAT(encode_frames(model, poses.data(), 20, 45, {{0, 20}}).error().message,
             Contains("45 floats per frame, the model 48"));
  CHECK_THAT(encode_frames(model, poses.data(), 20, 48, {{0, 19}}).error().message,
             Contains("do not cover all frames"));
  poses[5 * 48 + 2] = std::nanf("");
  CHECK_THAT(encode_frames(model, poses.data(), 20, 48, {{0, 20}}).error().message,
             Contains("value 242 is NaN"));
  EncodeWorkspace tape;
  std::vector<float> codes(128);
  CHECK_THAT(encode_stretch(model, poses.data(), 0, codes.data(), tape).error().message,
             Contains("at least one frame"));
}

TEST_CASE("encoding reports its progress and codes exactly as without it", "[encoder][codes]") {
  const EncoderModel<float> model = model48();
  const std::int64_t frames = 170 * 70;  // 140 runs: several reports per thread
  const std::vector<float> poses = test::synthetic_motion(static_cast<int>(frames), 48, 2);
  std::vector<ClipSpan> clips;
  for (std::int64_t c = 0; c < 70; ++c) clips.push_back({170 * c, 170});
  Result<std::vector<float>> quiet = encode_frames(model, poses.data(), frames, 48, clips);
  std::vector<std::int64_t> seen;
  Result<std::vector<float>> told = encode_frames(model, poses.data(), frames, 48, clips, 2,
                                                  [&](std::int64_t done, std::int64_t total) {
                                                    CHECK(total == frames);
                                                    seen.push_back(done);
                                                  });
  REQUIRE(quiet.ok());
  REQUIRE(told.ok());
  CHECK(quiet.value() == told.value());
  REQUIRE(seen.size() >= 3);
  CHECK(std::is_sorted(seen.begin(), seen.end()));
  CHECK(seen.back() == frames);
}
