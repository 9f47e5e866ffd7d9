#include "posetree/import/scene_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "scene_sampler.h"

namespace posetree {
namespace {

bool is_helper(const aiNode* node) {
  return std::string_view(node->mName.C_Str()).find("$AssimpFbx$") != std::string_view::npos;
}

bool is_gltf(const std::string& path) {
  const std::string ext = to_lower(std::filesystem::path(path).extension().string());
  return ext == ".glb" || ext == ".gltf";
}

// Every node in preorder (parents first) with its parent's position in the list.
void flatten(const aiNode* node, int parent, std::vector<SceneNode>& out) {
  const int self = static_cast<int>(out.size());
  out.push_back({node, parent});
  for (unsigned i = 0; i < node->mNumChildren; ++i) flatten(node->mChildren[i], self, out);
}

// Nodes that carry the skeleton: skin bones, animated nodes and their ancestors.
std::vector<bool> skeleton_nodes(const aiScene& scene, const std::vector<SceneNode>& nodes,
                                 const aiAnimation& anim) {
  std::map<std::string, int> by_name;
  for (std::size_t i = 0; i < nodes.size(); ++i) by_name.emplace(nodes[i].node->mName.C_Str(), i);
  std::vector<bool> used(nodes.size(), false);
  const auto mark = [&](const std::string& name) {
    const auto it = by_name.find(name);
    for (int n = it == by_name.end() ? -1 : it->second; n >= 0 && !used[n]; n = nodes[n].parent)
      used[n] = true;
  };
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    for (unsigned b = 0; b < scene.mMeshes[m]->mNumBones; ++b)
      mark(scene.mMeshes[m]->mBones[b]->mName.C_Str());
  }
  for (unsigned c = 0; c < anim.mNumChannels; ++c) mark(anim.mChannels[c]->mNodeName.C_Str());
  return used;
}

// Skin bind poses (global, scene space) by node name: the inverse of each bone's offset matrix,
// taken into the scene by its mesh node's transform.
std::map<std::string, Eigen::Matrix4d> skin_binds(const aiScene& scene,
                                                  const std::vector<SceneNode>& nodes,
                                                  const std::vector<Eigen::Matrix4d>& rest) {
  std::map<std::string, Eigen::Matrix4d> binds;
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    for (unsigned k = 0; k < nodes[n].node->mNumMeshes; ++k) {
      const aiMesh* mesh = scene.mMeshes[nodes[n].node->mMeshes[k]];
      for (unsigned b = 0; b < mesh->mNumBones; ++b) {
        const Eigen::Matrix4d offset = to_eigen(mesh->mBones[b]->mOffsetMatrix);
        if (std::abs(offset.topLeftCorner<3, 3>().determinant()) < 1e-12) continue;
        binds.emplace(mesh->mBones[b]->mName.C_Str(), rest[n] * offset.inverse());
      }
    }
  }
  return binds;
}

}  // namespace

bool is_scene_file(const std::string& path) {
  const std::string ext = to_lower(std::filesystem::path(path).extension().string());
  return ext == ".fbx" || ext == ".glb" || ext == ".gltf" || ext == ".dae";
}

Result<SceneClip> read_scene(const std::string& path, double fps, std::size_t skip_frames) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return Error{path + ": cannot open: no such file"};
  Assimp::Importer importer;
  // Keep the pivot helper nodes (each with its own channel) and fold them here, which stays exact
  // where assimp's own collapsing would drop an animated pivot.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, true);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_REMOVE_EMPTY_BONES, false);
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (!scene || !scene->mRootNode) {
    return Error{path + ": cannot read: " + std::string(importer.GetErrorString())};
  }
  if (scene->mNumAnimations == 0 || scene->mAnimations[0]->mNumChannels == 0) {
    return Error{path + ": no animation (a motion file needs animated joints)"};
  }
  const aiAnimation& anim = *scene->mAnimations[0];
  std::vector<SceneNode> nodes;
  flatten(scene->mRootNode, -1, nodes);
  if (nodes.size() > kBvhMaxJoints) {
    return Error{path + ": " + std::to_string(nodes.size()) + " nodes (at most " +
                 std::to_string(kBvhMaxJoints) + ")"};
  }
  Result<SceneSampler> sampler = SceneSampler::make(path, anim, nodes);
  if (!sampler) return sampler.error();
  const std::vector<bool> used = skeleton_nodes(*scene, nodes, anim);

  SceneClip out;
  out.key_fps = sampler.value().key_fps();
  out.key_frames = sampler.value().key_frames();
  if (skip_frames >= out.key_frames) {
    return Error{path + ": no frames left after skipping " + std::to_string(skip_frames) + " of " +
                 std::to_string(out.key_frames)};
  }
  const double start = sampler.value().first_key_seconds() + skip_frames / out.key_fps;
  const double end = sampler.value().last_key_seconds();
  const auto frames = static_cast<std::size_t>(std::floor((end - start) * fps + 1e-6)) + 1;
  if (frames > static_cast<std::size_t>(kMaxSourceFrames)) {
    return Error{path + ": " + std::to_string(frames) + " frames at " + std::to_string(fps) +
                 " fps (too many)"};
  }

  RawClip& clip = out.clip;
  clip.source = path;
  clip.format =
      is_gltf(path) ? "gltf" : to_lower(std::filesystem::path(path).extension().string().substr(1));
  clip.fps = fps;
  // Joints: skeleton nodes other than helpers, each under its nearest such ancestor.
  std::vector<int> joint_of(nodes.size(), -1);
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    if (!used[n] || is_helper(nodes[n].node)) continue;
    int p = nodes[n].parent;
    while (p >= 0 && joint_of[p] < 0) p = nodes[p].parent;
    joint_of[n] = static_cast<int>(clip.joint_names.size());
    clip.joint_names.push_back(nodes[n].node->mName.C_Str());
    clip.parents.push_back(p < 0 ? -1 : joint_of[p]);
  }
  if (clip.joint_names.size() < 2)
    return Error{path + ": no skeleton (no bones or animated nodes)"};
  const std::size_t joints = clip.joint_names.size();

  const std::vector<Eigen::Matrix4d> rest = sampler.value().rest_globals();
  const std::map<std::string, Eigen::Matrix4d> binds = skin_binds(*scene, nodes, rest);
  clip.rest.resize(joints);
  clip.rest_rotations.resize(joints);
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    if (joint_of[n] < 0) continue;
    const auto bind = binds.find(nodes[n].node->mName.C_Str());
    const Eigen::Matrix4d& m = bind == binds.end() ? rest[n] : bind->second;
    clip.rest[joint_of[n]] = m.topRightCorner<3, 1>();
    clip.rest_rotations[joint_of[n]] = rotation_part(m);
  }
  // Frame 0 is the first key frame (a first-frame rest pose), the samples follow it.
  clip.positions.resize((frames + 1) * joints * 3);
  clip.rotations.resize((frames + 1) * joints);
  std::vector<Eigen::Matrix4d> global;
  for (std::size_t f = 0; f <= frames; ++f) {
    const double first = sampler.value().first_key_seconds();
    sampler.value().globals_at(f == 0 ? first : start + (f - 1) / fps, global);
    for (std::size_t n = 0; n < nodes.size(); ++n) {
      const int j = joint_of[n];
      if (j < 0) continue;
      for (int k = 0; k < 3; ++k) clip.positions[3 * (f * joints + j) + k] = global[n](k, 3);
      clip.rotations[f * joints + j] = rotation_part(global[n]);
    }
  }
  return out;
}

}  // namespace posetree
