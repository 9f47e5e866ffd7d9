// A raw window sent as a source skeleton's own joints: validated, then mapped to the 16 joints and
// turned Y up by the importer's own joint maps (posetree_joint_maps), so that a stream of a rig's
// joints is read as `posetree-build import` reads that rig's files.
#include <optional>

#include "handlers.h"
#include "posetree/import/joint_map.h"
#include "posetree/import/pose_normalizer.h"

namespace posetree::daemon::detail {
namespace {

// A skeleton larger than any rig's (Mixamo: 65, CMU ASF: 31; a face rig's few hundred).
constexpr std::uint32_t kMaxSkeletonJoints = 1024;

// The skeleton's names and parents into `clip`, or false naming the field at fault.
bool read_skeleton(const pr::WindowQuery& query, RawClip& clip, Workspace& ws, Outcome& failure) {
  const auto* names = query.joint_names();
  const auto* parents = query.joint_parents();
  const std::uint32_t joints = names->size();
  if (joints > kMaxSkeletonJoints) {
    failure =
        fail(ws, pr::StatusCode::Oversized, "knn: window.joint_names has %u joints, more than %u",
             joints, kMaxSkeletonJoints);
    return false;
  }
  if (parents == nullptr || parents->size() != joints) {
    failure = fail(ws, pr::StatusCode::InvalidArgument,
                   "knn: window.joint_parents has %u entries, not one per joint (%u)",
                   parents ? parents->size() : 0u, joints);
    return false;
  }
  clip.joint_names.resize(joints);
  clip.parents.resize(joints);
  for (std::uint32_t j = 0; j < joints; ++j) {
    const fb::String* name = names->Get(j);
    if (name == nullptr || name->size() == 0) {
      failure =
          fail(ws, pr::StatusCode::InvalidArgument, "knn: window.joint_names[%u] is empty", j);
      return false;
    }
    clip.joint_names[j] = name->str();
    // Parents before children: the joint maps walk up the hierarchy, which a cycle would hang.
    const std::int32_t p = parents->Get(j);
    if (p < -1 || p >= static_cast<std::int32_t>(j) || (j > 0 && p < 0) || (j == 0 && p != -1)) {
      failure = fail(ws, pr::StatusCode::InvalidArgument,
                     "knn: window.joint_parents[%u] = %d, not a joint before it (the root, joint "
                     "0, has -1)",
                     j, p);
      return false;
    }
    clip.parents[j] = p;
  }
  return true;
}

}  // namespace

bool map_skeleton_window(const pr::WindowQuery& query, const Limits& limits, Workspace& ws,
                         std::uint32_t& frames, Outcome& failure) {
  RawClip clip;
  clip.source = "knn: window.joint_names";
  clip.fps = query.fps();
  if (!read_skeleton(query, clip, ws, failure)) return false;
  const auto joints = static_cast<std::uint32_t>(clip.joint_count());
  const fb::Vector<float>* positions = query.positions();
  if (!window_frame_count(positions, joints, limits, ws, frames, failure)) return false;
  if (!read_finite_window(*positions, "positions", joints, clip.positions, ws, failure))
    return false;
  std::vector<double> rest;
  if (const fb::Vector<float>* given = query.rest()) {
    if (given->size() != 3 * joints) {
      failure = fail(ws, pr::StatusCode::InvalidArgument,
                     "knn: window.rest has %u floats, not %u (%u joints x 3)", given->size(),
                     3 * joints, joints);
      return false;
    }
    if (!read_finite_window(*given, "rest", joints, rest, ws, failure)) return false;
  } else {
    rest.assign(clip.positions.begin(), clip.positions.begin() + 3 * joints);  // the first frame
  }
  for (std::uint32_t j = 0; j < joints; ++j)
    clip.rest.emplace_back(rest[3 * j], rest[3 * j + 1], rest[3 * j + 2]);
  // The importer's steps, in its order: the map (built-in, else detected), its rest bones, the
  // up axis, the 16 joints Y up.
  const Result<JointMap> map = resolve_joint_map(clip, std::nullopt);
  Status bones = map ? check_rest_bones(clip, map.value()) : Status(map.error());
  if (!bones) {
    failure = fail(ws, pr::StatusCode::InvalidArgument, "%s", bones.error().message.c_str());
    return false;
  }
  const UpAxis up = detect_up_axis(clip, map.value());
  ws.window_xyz = extract_joints(clip, map.value(), rotation_to_y_up(up), 0).xyz;
  return true;
}

}  // namespace posetree::daemon::detail
