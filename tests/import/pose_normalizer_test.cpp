#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include <Eigen/LU>

#include "posetree/core/resampler.h"
#include "posetree/import/pose_normalizer.h"

using namespace posetree;

namespace {

// A random but plausible source pose: every bone a random direction and length.
std::vector<double> random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> p(kPoseFloats);
  for (int k = 0; k < 3; ++k) p[k] = 5 * u(rng);
  for (int j = 1; j < kJointCount; ++j) {
    for (int k = 0; k < 3; ++k) p[3 * j + k] = p[3 * kJointParent[j] + k] + 20 * u(rng);
  }
  return p;
}

std::vector<float> normalized(const std::vector<double>& pose) {
  std::vector<float> out(kPoseFloats);
  FacingState facing;
  normalize_frame(pose.data(), pose.data(), facing, out.data());
  return out;
}

double bone_length(const float* p, int j) {
  const int q = kJointParent[j];
  return std::sqrt(std::pow(p[3 * j] - p[3 * q], 2) + std::pow(p[3 * j + 1] - p[3 * q + 1], 2) +
                   std::pow(p[3 * j + 2] - p[3 * q + 2], 2));
}

}  // namespace

TEST_CASE("normalized frames: standard bones, root at origin, hip line along +x", "[normalize]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<float> p = normalized(random_pose(rng));
    CHECK(p[0] == 0.0f);
    CHECK(p[1] == 0.0f);
    CHECK(p[2] == 0.0f);
    for (int j = 1; j < kJointCount; ++j)
      CHECK(bone_length(p.data(), j) == Approx(kStandardBoneLength[j]).epsilon(1e-6));
    CHECK(std::abs(p[3 * kLHip + 2] - p[3 * kRHip + 2]) < 1e-6);
    CHECK(p[3 * kLHip] - p[3 * kRHip] > 0);
  }
}

TEST_CASE("normalization keeps bone directions and forgets position and heading", "[normalize]") {
  std::mt19937 rng(11);
  const std::vector<double> pose = random_pose(rng);
  const std::vector<float> base = normalized(pose);
  // The same pose moved and turned about the vertical axis normalizes to the same frame.
  const double a = 1.234;
  std::vector<double> moved(kPoseFloats);
  for (int j = 0; j < kJointCount; ++j) {
    const double x = pose[3 * j];
    const double z = pose[3 * j + 2];
    moved[3 * j] = std::cos(a) * x + std::sin(a) * z + 40;
    moved[3 * j + 1] = pose[3 * j + 1] - 7;
    moved[3 * j + 2] = -std::sin(a) * x + std::cos(a) * z + 3;
  }
  const std::vector<float> again = normalized(moved);
  for (int k = 0; k < kPoseFloats; ++k) CHECK(again[k] == Approx(base[k]).margin(1e-5));
  // A bone's direction survives: the knee-ankle direction's vertical part is unchanged.
  const double src_dy = pose[3 * kLAnkle + 1] - pose[3 * kLKnee + 1];
  double src_len = 0;
  for (int k = 0; k < 3; ++k) src_len += std::pow(pose[3 * kLAnkle + k] - pose[3 * kLKnee + k], 2);
  const double out_dy = base[3 * kLAnkle + 1] - base[3 * kLKnee + 1];
  CHECK(out_dy / kStandardBoneLength[kLAnkle] == Approx(src_dy / std::sqrt(src_len)).margin(1e-5));
}

TEST_CASE("up axes parse, and their rotations take that axis to +Y", "[normalize]") {
  for (const char* name : {"x", "-x", "+y", "-y", "z", "-Z"}) {
    Result<UpAxis> axis = parse_up_axis(name);
    REQUIRE(axis.ok());
    const Eigen::Matrix3d r = rotation_to_y_up(axis.value());
    CHECK(r.determinant() == Approx(1.0));
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    const int i = static_cast<int>(axis.value()) / 2;
    v[i] = static_cast<int>(axis.value()) % 2 ? -1 : 1;
    CHECK((r * v - Eigen::Vector3d::UnitY()).norm() < 1e-12);
  }
  CHECK_FALSE(parse_up_axis("up").ok());
}

TEST_CASE("resampling: 120 to 30 fps takes every 4th frame, 24 to 30 interpolates", "[resample]") {
  JointTrack track;
  track.fps = 120;
  for (int f = 0; f < 9; ++f) {
    for (int c = 0; c < kPoseFloats; ++c) track.xyz.push_back(f * 10.0 + c);
  }
  const JointTrack down = resample(track, 30);
  REQUIRE(down.frame_count() == 3);
  CHECK(down.xyz[kPoseFloats * 2 + 5] == 80.0 + 5);
  track.fps = 24;
  const JointTrack up = resample(track, 30);
  REQUIRE(up.frame_count() == 11);  // 8 / 24 s = 1/3 s: frames 0 .. 10 at 30 fps
  // Frame 3 at t = 0.1 s is source frame 2.4.
  CHECK(up.xyz[kPoseFloats * 3] == Approx(24.0));
  CHECK(up.xyz[kPoseFloats * 10] == Approx(80.0));
}
