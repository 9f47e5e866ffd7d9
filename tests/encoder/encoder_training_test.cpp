// Training: the loss falls on a simple motion, runs repeat exactly for a seed, resume continues.
#include <catch2/catch.hpp>

#include <filesystem>

#include "encoder_test_data.h"
#include "posetree/encoder/adam.h"
#include "posetree/encoder/trainer.h"
#include "test_support.h"

using namespace posetree;
using namespace posetree::encoder;
using Catch::Matchers::Contains;

namespace {

TrainOptions small_options() {
  TrainOptions o;
  o.config.input_dim = 6;
  o.config.hidden = 12;
  o.config.code_dim = 8;
  o.config.decoder_width = 24;
  o.config.context = 4;
  o.config.segment = 24;
  o.epochs = 4;
  o.batch_segments = 3;
  o.beta = 0.1;
  o.seed = 3;
  return o;
}

struct Motion {
  std::vector<float> poses = test::synthetic_motion(200, 6, 9);
  std::vector<ClipSpan> clips = {{0, 120}, {120, 80}};
};

Result<EncoderModel<float>> train(const Motion& m, const TrainOptions& o,
                                  std::vector<EpochReport>* reports = nullptr) {
  return train_encoder(m.poses.data(), 200, m.clips, o, [reports](const EpochReport& r) {
    if (reports) reports->push_back(r);
  });
}

}  // namespace

TEST_CASE("Adam takes the textbook first step", "[encoder][training]") {
  std::vector<float> p = {1.0f, -2.0f};
  AdamState s = make_adam_state(2);
  adam_step(p, {0.5f, -4.0f}, 0.1, s);
  // Bias-corrected first step is lr * g / |g| (up to epsilon).
  CHECK(p[0] == Approx(0.9f).epsilon(1e-6));
  CHECK(p[1] == Approx(-1.9f).epsilon(1e-6));
  CHECK(s.step == 1);
}

TEST_CASE("the learning rate holds, falls linearly, then holds", "[encoder][training]") {
  TrainOptions o;
  o.epochs = 100;
  CHECK(learning_rate(o, 0) == 1e-3);
  CHECK(learning_rate(o, 10) == 1e-3);
  CHECK(learning_rate(o, 45) == Approx(5.5e-4));
  CHECK(learning_rate(o, 80) == 1e-4);
  CHECK(learning_rate(o, 99) == 1e-4);
}

TEST_CASE("a tiny model learns to reconstruct a simple motion", "[encoder][training]") {
  Motion m;
  TrainOptions o = small_options();
  o.epochs = 60;
  o.lr_start = 1e-2;
  o.lr_end = 1e-3;
  std::vector<EpochReport> reports;
  Result<EncoderModel<float>> model = train(m, o, &reports);
  REQUIRE(model.ok());
  REQUIRE(reports.size() == 60);
  INFO("first " << reports.front().reconstruction << ", last " << reports.back().reconstruction);
  CHECK(reports.back().reconstruction < 0.15 * reports.front().reconstruction);
  CHECK(reports.back().steps == reports.front().steps);
  CHECK(reports.back().lr == Approx(1e-3));
}

TEST_CASE("training is deterministic for a seed and differs across seeds", "[encoder][training]") {
  Motion m;
  TrainOptions o = small_options();
  Result<EncoderModel<float>> a = train(m, o);
  Result<EncoderModel<float>> b = train(m, o);
  o.seed = 4;
  Result<EncoderModel<float>> c = train(m, o);
  REQUIRE((a.ok() && b.ok() && c.ok()));
  CHECK(a.value().params == b.value().params);
  CHECK(a.value().params != c.value().params);
}

TEST_CASE("a run resumed from a checkpoint ends where the uninterrupted run ends",
          "[encoder][training]") {
  Motion m;
  const std::string dir = test::make_temp_dir("encoder-resume");
  TrainOptions o = small_options();
  o.checkpoint_path = dir + "/full.ckpt";
  o.checkpoint_every = 2;
  const std::string midway = dir + "/midway.ckpt";
  Result<EncoderModel<float>> full =
      train_encoder(m.poses.data(), 200, m.clips, o, [&](const EpochReport& r) {
        if (r.epoch == 2) std::filesystem::copy_file(o.checkpoint_path, midway);
      });
  REQUIRE(full.ok());
  o.checkpoint_path = midway;
  o.resume = true;
  std::vector<EpochReport> reports;
  Result<EncoderModel<float>> resumed = train(m, o, &reports);
  REQUIRE(resumed.ok());
  REQUIRE(reports.size() == 2);
  CHECK(reports.front().epoch == 3);
  CHECK(resumed.value().params == full.value().params);

  o.seed = 99;
  Result<EncoderModel<float>> other = train(m, o);
  REQUIRE_FALSE(other.ok());
  CHECK_THAT(other.error().message, Contains("midway.ckpt: checkpoint: written with other"));
}

TEST_CASE("training refuses bad options", "[encoder][training]") {
  Motion m;
  TrainOptions o = small_options();
  o.beta = -1;
  CHECK_THAT(train(m, o).error().message, Contains("--beta"));
  o = small_options();
  o.epochs = 0;
  CHECK_THAT(train(m, o).error().message, Contains("--epochs"));
  o = small_options();
  o.config.hidden = 0;
  CHECK_THAT(train(m, o).error().message, Contains("hidden = 0"));
}
