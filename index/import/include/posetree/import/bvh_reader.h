// BVH (Biovision hierarchy) files: any hierarchy, channel order, position channels and frame time.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "posetree/core/result.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

enum class BvhChannel : std::uint8_t { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

// One joint of the hierarchy; End Sites are joints named "<parent>_end" without channels.
struct BvhJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<BvhChannel> channels;
  bool end_site = false;
};

// A parsed BVH file: hierarchy plus frames x channels motion values (degrees, file units).
struct BvhFile {
  std::vector<BvhJoint> joints;
  std::size_t channel_count = 0;
  std::size_t frame_count = 0;
  double frame_time = 0;
  std::vector<double> values;
};

// Limits against hostile files.
constexpr std::size_t kBvhMaxJoints = 4096;
constexpr std::size_t kBvhMaxDepth = 256;
constexpr long long kMaxSourceFrames = 10'000'000;  // 23 hours at 120 fps
constexpr double kMinFrameTime = 1e-4;              // 10 kHz
constexpr double kMaxFrameTime = 1.0;               // 1 Hz

// Parses BVH text; errors name `path` and the line.
Result<BvhFile> parse_bvh(std::string_view text, const std::string& path);

// Global joint positions of every frame by forward kinematics.
RawClip bvh_to_raw_clip(const BvhFile& bvh, const std::string& path);

// read_text_file + parse_bvh + bvh_to_raw_clip.
Result<RawClip> read_bvh(const std::string& path);

}  // namespace posetree
