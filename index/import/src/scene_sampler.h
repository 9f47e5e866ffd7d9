// Evaluates an assimp animation's channels at any time: each node's local transform from its
// channel's keys (linear positions and scales, spherical rotations), composed down the hierarchy.
#pragma once

#include <string>
#include <vector>

#include <assimp/anim.h>
#include <assimp/scene.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "posetree/core/result.h"

namespace posetree {

// A node of the scene in preorder with its parent's index (-1 for the root).
struct SceneNode {
  const aiNode* node = nullptr;
  int parent = -1;
};

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m);

// The rotation of a transform's 3x3 part with any scale taken out (its polar factor).
Eigen::Quaterniond rotation_part(const Eigen::Matrix4d& m);

class SceneSampler {
 public:
  // Checks every key (finite values, times in order); errors name the file and the node.
  static Result<SceneSampler> make(const std::string& path, const aiAnimation& anim,
                                   const std::vector<SceneNode>& nodes);

  double key_fps() const { return key_fps_; }
  std::size_t key_frames() const { return key_frames_; }
  double first_key_seconds() const { return first_; }
  double last_key_seconds() const { return last_; }

  // Global transforms of every node at rest (their own transforms, no animation).
  std::vector<Eigen::Matrix4d> rest_globals() const;
  // Global transforms of every node at `seconds`.
  void globals_at(double seconds, std::vector<Eigen::Matrix4d>& out) const;

 private:
  const std::vector<SceneNode>* nodes_ = nullptr;
  std::vector<const aiNodeAnim*> channel_;  // per node, or null
  double ticks_per_second_ = 25;
  double key_fps_ = 0;
  std::size_t key_frames_ = 0;
  double first_ = 0, last_ = 0;
};

}  // namespace posetree
