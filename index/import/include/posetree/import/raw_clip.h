// A clip as a reader produced it: the source skeleton's joints and their global positions per
// frame.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace posetree {

// Source units and axes are kept; normalization happens later (pose_normalizer.h).
struct RawClip {
  std::string name;    // the file's stem, e.g. "01_01"
  std::string source;  // the path it was read from
  std::string format;  // "bvh", "asf/amc", "fbx", "gltf", ...
  double fps = 0;      // source frame rate
  std::vector<std::string> joint_names;
  std::vector<int> parents;           // -1 for the root; parents precede children
  std::vector<Eigen::Vector3d> rest;  // joint positions with every rotation at zero
  std::vector<double> positions;      // frames x joints x 3, global positions
  // Global rotation of each joint's frame (the one its children's offsets turn with): at rest
  // (the bind pose; identity for BVH) and per frame (frames x joints).
  std::vector<Eigen::Quaterniond> rest_rotations;
  std::vector<Eigen::Quaterniond> rotations;

  std::size_t joint_count() const { return joint_names.size(); }
  std::size_t frame_count() const {
    return joint_names.empty() ? 0 : positions.size() / (3 * joint_names.size());
  }
  Eigen::Vector3d position(std::size_t frame, std::size_t joint) const {
    const double* p = &positions[3 * (frame * joint_names.size() + joint)];
    return {p[0], p[1], p[2]};
  }
  const Eigen::Quaterniond& rotation(std::size_t frame, std::size_t joint) const {
    return rotations[frame * joint_names.size() + joint];
  }
  // Index of the joint with this exact name, or -1.
  int find_joint(const std::string& joint_name) const;
};

}  // namespace posetree
