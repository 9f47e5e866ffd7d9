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
  TrainOptions o = small_options();
  o.isa = GENERATE(Isa::kBaseline, Isa::kAvx2, Isa::kAvx512);
  INFO(isa_name(o.isa));
  const std::string dir = test::make_temp_dir(std::string("encoder-resume-") + isa_name(o.isa));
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

TEST_CASE("a training budget draws its segments across the library, inside each clip",
          "[encoder][training]") {
  TrainOptions o = small_options();
  o.budget_segments = 1000;
  o.round_segments = 300;
  const std::vector<ClipSpan> clips = {{0, 120}, {120, 10}, {130, 270}};  // 400 frames
  CHECK(training_rounds(o) == 4);
  std::vector<double> coded(3, 0.0);
  std::int64_t total = 0;
  for (int round = 0; round < training_rounds(o); ++round) {
    const std::vector<Segment> segs = epoch_segments(clips, o, round);
    CHECK(segs.size() == (round < 3 ? 300u : 100u));
    for (const Segment& s : segs) {
      const ClipSpan& c = clips[static_cast<std::size_t>(s.clip)];
      CHECK(s.input_begin >= c.first);
      CHECK(s.input_begin <= s.code_begin);
      CHECK(s.code_begin < s.code_end);
      CHECK(s.code_end <= s.input_end);
      CHECK(s.input_end <= c.first + c.count);
      CHECK(s.code_end - s.code_begin == std::min<std::int64_t>(o.config.segment, c.count));
      CHECK(s.code_begin - s.input_begin ==
            std::min<std::int64_t>(o.config.context, s.code_begin - c.first));
      coded[static_cast<std::size_t>(s.clip)] += 1;
    }
    total += static_cast<std::int64_t>(segs.size());
  }
  CHECK(total == 1000);
  // Segments start at frames drawn uniformly over the library: clips count by their length.
  CHECK(coded[0] / total == Approx(120.0 / 400).margin(0.05));
  CHECK(coded[1] / total == Approx(10.0 / 400).margin(0.02));
  CHECK(coded[2] / total == Approx(270.0 / 400).margin(0.05));
  // Seeded: the same round again is the same draw; another round is another.
  CHECK(epoch_segments(clips, o, 1)[7].code_begin == epoch_segments(clips, o, 1)[7].code_begin);
  const auto a = epoch_segments(clips, o, 0);
  const auto b = epoch_segments(clips, o, 1);
  int same = 0;
  for (std::size_t k = 0; k < 100; ++k) same += a[k].code_begin == b[k].code_begin;
  CHECK(same < 20);
}

TEST_CASE("the preset's cap switches only libraries whose epochs would cost more",
          "[encoder][training]") {
  TrainOptions o = small_options();  // 4 epochs; segment 24
  const std::vector<ClipSpan> small = {{0, 120}, {120, 80}};
  const std::int64_t per_epoch = segments_per_epoch(small, o);
  CHECK(per_epoch == 9);  // 5 cuts of 24 in 120 frames, 4 in 80
  CHECK(segment_steps(small, o) == 36);
  CHECK_FALSE(cap_training(small, 36, o));
  CHECK(o.budget_segments == 0);
  CHECK(cap_training(small, 35, o));
  CHECK(o.budget_segments == 35);
  CHECK(segment_steps(small, o) == 35);
  CHECK(training_rounds(o) == 1);
}

TEST_CASE("budgeted training learns, repeats for a seed, and resumes to the same model",
          "[encoder][training]") {
  const Motion m;
  TrainOptions o = small_options();
  o.isa = GENERATE(Isa::kBaseline, Isa::kAvx2, Isa::kAvx512);
  INFO(isa_name(o.isa));
  o.budget_segments = 240;
  o.round_segments = 24;
  std::vector<EpochReport> reports;
  auto first = train(m, o, &reports);
  REQUIRE(first.ok());
  REQUIRE(reports.size() == 10);
  CHECK(reports.back().epochs == 10);
  CHECK(reports.back().steps == 8);  // 24 segments, 3 a step
  CHECK(reports.back().reconstruction < reports.front().reconstruction);
  auto again = train(m, o);
  REQUIRE(again.ok());
  CHECK(again.value().params == first.value().params);

  // Resumed from the checkpoint after round 2, it ends with the uninterrupted run's model.
  const std::string dir = test::make_temp_dir(std::string("budget-resume-") + isa_name(o.isa));
  o.checkpoint_path = dir + "/full.ckpt";
  o.checkpoint_every = 2;
  const std::string midway = dir + "/midway.ckpt";
  auto full = train_encoder(m.poses.data(), 200, m.clips, o, [&](const EpochReport& r) {
    if (r.epoch == 2) std::filesystem::copy_file(o.checkpoint_path, midway);
  });
  REQUIRE(full.ok());
  CHECK(full.value().params == first.value().params);
  o.checkpoint_path = midway;
  o.resume = true;
  std::vector<EpochReport> resumed_reports;
  auto resumed = train(m, o, &resumed_reports);
  REQUIRE(resumed.ok());
  REQUIRE(resumed_reports.size() == 8);
  CHECK(resumed_reports.front().epoch == 3);
  CHECK(resumed.value().params == first.value().params);
  // A checkpoint of a budgeted run is not one of an epoch run.
  TrainOptions epochs = small_options();
  epochs.checkpoint_path = midway;
  epochs.resume = true;
  auto refused = train(m, epochs);
  REQUIRE_FALSE(refused.ok());
  CHECK_THAT(refused.error().message, Contains("other training options"));
}
