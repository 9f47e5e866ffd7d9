// FBX, glTF 2 (.gltf, .glb) and COLLADA files through assimp: the skeleton from the node hierarchy
// with its rest pose, the animation sampled at a chosen frame rate.
#pragma once

#include <cstddef>
#include <string>

#include "posetree/core/result.h"
#include "posetree/import/raw_clip.h"

namespace posetree {

// A scene file's first animation: its first key frame, then samples at `fps` from its
// `skip_frames`-th key frame on.
struct SceneClip {
  RawClip clip;        // fps = the sampling rate; frame 0 = the first key frame
  double key_fps = 0;  // the rate of the animation's keys (the file's own frame rate)
  std::size_t key_frames = 0;
};

// True for the extensions read_scene handles (.fbx, .glb, .gltf, .dae; any case).
bool is_scene_file(const std::string& path);

// Joints are the scene's nodes that are skin bones or animated, and their ancestors; assimp's
// "$AssimpFbx$" helper nodes (FBX pivots, pre/post rotations) are folded into the node they
// serve. The rest pose: glTF's inverse bind matrices where a node is a skin joint, otherwise (and
// in FBX) each node's own rest transform. Errors name the file.
Result<SceneClip> read_scene(const std::string& path, double fps, std::size_t skip_frames);

}  // namespace posetree
