// Rig augmentation: per clip and round, constant bone turns and lengths, seeded, in training.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include <Eigen/Core>

#include "encoder_test_data.h"
#include "posetree/core/skeleton16.h"
#include "posetree/encoder/rig_augmentation.h"
#include "posetree/encoder/trainer.h"
#include "test_support.h"

using namespace posetree;
using namespace posetree::encoder;
using Catch::Matchers::Contains;

namespace {

const std::vector<ClipSpan> kClips = {{0, 50}, {50, 30}};
const std::vector<float> kPoses = test::synthetic_motion(80, kPoseFloats, 5);

Eigen::Vector3d bone(const std::vector<float>& poses, std::int64_t f, int j) {
  const float* p = poses.data() + f * kPoseFloats;
  const int q = kJointParent[j];
  return {double(p[3 * j]) - p[3 * q], double(p[3 * j + 1]) - p[3 * q + 1],
          double(p[3 * j + 2]) - p[3 * q + 2]};
}

}  // namespace

TEST_CASE("rig augmentation repeats for a seed and round and differs otherwise",
          "[encoder][augmentation]") {
  const RigAugmentation a{5.0, 0.05};
  std::vector<float> x, y, z, w;
  augment_rigs(kPoses.data(), kClips, a, 7, 3, x);
  augment_rigs(kPoses.data(), kClips, a, 7, 3, y);
  augment_rigs(kPoses.data(), kClips, a, 7, 4, z);
  augment_rigs(kPoses.data(), kClips, a, 8, 3, w);
  REQUIRE(x.size() == kPoses.size());
  CHECK(x == y);
  CHECK(x != z);
  CHECK(x != w);
  CHECK(x != kPoses);
}

TEST_CASE("rest noise turns each bone by one rotation per clip, keeping lengths and the root",
          "[encoder][augmentation]") {
  std::vector<float> out;
  augment_rigs(kPoses.data(), kClips, RigAugmentation{10.0, 0.0}, 1, 0, out);
  double turned = 0;
  int bones = 0;
  for (const ClipSpan& c : kClips) {
    const std::int64_t f0 = c.first, f1 = c.first + c.count - 1;
    for (int k = 0; k < 3; ++k) CHECK(out[f0 * kPoseFloats + k] == kPoses[f0 * kPoseFloats + k]);
    for (int j = 1; j < kJointCount; ++j) {
      const Eigen::Vector3d a0 = bone(kPoses, f0, j), a1 = bone(kPoses, f1, j);
      const Eigen::Vector3d b0 = bone(out, f0, j), b1 = bone(out, f1, j);
      CHECK(b0.norm() == Approx(a0.norm()).epsilon(1e-5));
      // One rotation for the whole clip keeps the angle between two frames' bones.
      CHECK(b0.dot(b1) == Approx(a0.dot(a1)).epsilon(1e-4).margin(1e-5));
      turned += std::acos(std::clamp(a0.dot(b0) / (a0.norm() * b0.norm()), -1.0, 1.0));
      ++bones;
    }
  }
  // The turn's angle is 10 degrees times a chi with 3 degrees of freedom (mean 1.6); a bone
  // turned about an axis near its own direction moves less.
  const double mean_degrees = turned / bones * 180.0 / 3.14159265358979323846;
  CHECK(mean_degrees > 4.0);
  CHECK(mean_degrees < 20.0);
}

TEST_CASE("length noise scales each bone by one factor per clip, keeping its direction",
          "[encoder][augmentation]") {
  std::vector<float> out;
  augment_rigs(kPoses.data(), kClips, RigAugmentation{0.0, 0.1}, 2, 0, out);
  double spread = 0;
  for (const ClipSpan& c : kClips) {
    for (int j = 1; j < kJointCount; ++j) {
      const double s0 = bone(out, c.first, j).norm() / bone(kPoses, c.first, j).norm();
      const double s1 = bone(out, c.first + 7, j).norm() / bone(kPoses, c.first + 7, j).norm();
      CHECK(s1 == Approx(s0).epsilon(1e-4));
      CHECK(bone(out, c.first, j).normalized().dot(bone(kPoses, c.first, j).normalized()) ==
            Approx(1.0).epsilon(1e-6));
      spread += std::abs(s0 - 1.0);
    }
  }
  spread /= 2 * kBoneCount;
  CHECK(spread > 0.03);  // the mean |N(0, 0.1)| is 0.08
  CHECK(spread < 0.2);
}

TEST_CASE("augmented training repeats for a seed, differs from plain training and resumes",
          "[encoder][augmentation][training]") {
  TrainOptions o;
  o.config.input_dim = kPoseFloats;
  o.config.hidden = 6;
  o.config.code_dim = 4;
  o.config.decoder_width = 12;
  o.config.context = 3;
  o.config.segment = 12;
  o.epochs = 4;
  o.batch_segments = 3;
  o.seed = 11;
  const auto train = [&](const TrainOptions& options) {
    return train_encoder(kPoses.data(), 80, kClips, options, nullptr);
  };
  Result<EncoderModel<float>> plain = train(o);
  o.augmentation = RigAugmentation{6.0, 0.03};
  Result<EncoderModel<float>> a = train(o);
  Result<EncoderModel<float>> b = train(o);
  REQUIRE((plain.ok() && a.ok() && b.ok()));
  CHECK(a.value().params == b.value().params);
  CHECK(a.value().params != plain.value().params);
  // The input normalization comes from the unaugmented poses.
  CHECK(a.value().input_mean == plain.value().input_mean);

  const std::string dir = test::make_temp_dir("encoder-augment-resume");
  o.checkpoint_path = dir + "/full.ckpt";
  o.checkpoint_every = 2;
  const std::string midway = dir + "/midway.ckpt";
  Result<EncoderModel<float>> full =
      train_encoder(kPoses.data(), 80, kClips, o, [&](const EpochReport& r) {
        if (r.epoch == 2) std::filesystem::copy_file(o.checkpoint_path, midway);
      });
  REQUIRE(full.ok());
  CHECK(full.value().params == a.value().params);
  o.checkpoint_path = midway;
  o.resume = true;
  Result<EncoderModel<float>> resumed = train(o);
  REQUIRE(resumed.ok());
  CHECK(resumed.value().params == full.value().params);
  // A checkpoint of augmented training does not resume plain training.
  o.augmentation = RigAugmentation{};
  Result<EncoderModel<float>> other = train(o);
  REQUIRE_FALSE(other.ok());
  CHECK_THAT(other.error().message, Contains("checkpoint: written with other"));
}

TEST_CASE("rig augmentation refuses bad values and non-pose inputs", "[encoder][augmentation]") {
  CHECK_THAT(validate_rig_augmentation({-1.0, 0.0}).error().message, Contains("--augment-rest"));
  CHECK_THAT(validate_rig_augmentation({std::nan(""), 0.0}).error().message,
             Contains("--augment-rest"));
  CHECK_THAT(validate_rig_augmentation({0.0, 0.9}).error().message, Contains("--augment-length"));
  CHECK(validate_rig_augmentation({3.0, 0.05}).ok());
  TrainOptions o;
  o.config.input_dim = 6;
  o.augmentation = RigAugmentation{3.0, 0.0};
  const std::vector<float> poses = test::synthetic_motion(40, 6, 1);
  Result<EncoderModel<float>> m = train_encoder(poses.data(), 40, {{0, 40}}, o, nullptr);
  REQUIRE_FALSE(m.ok());
  CHECK_THAT(m.error().message, Contains("16-joint poses"));
}
