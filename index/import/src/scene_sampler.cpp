#include "scene_sampler.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/SVD>

namespace posetree {
namespace {

// Index of the last key at or before `ticks` (0 before the first).
template <typename Key>
unsigned key_before(const Key* keys, unsigned count, double ticks) {
  const Key* it = std::upper_bound(keys, keys + count, ticks,
                                   [](double t, const Key& k) { return t < k.mTime; });
  return it == keys ? 0 : static_cast<unsigned>(it - keys - 1);
}

template <typename Key>
double key_weight(const Key* keys, unsigned count, unsigned i, double ticks) {
  if (i + 1 >= count) return 0;
  const double span = keys[i + 1].mTime - keys[i].mTime;
  return span > 0 ? std::clamp((ticks - keys[i].mTime) / span, 0.0, 1.0) : 0;
}

Eigen::Vector3d lerp_vector(const aiVectorKey* keys, unsigned count, double ticks) {
  const unsigned i = key_before(keys, count, ticks);
  const double a = key_weight(keys, count, i, ticks);
  const aiVector3D& p = keys[i].mValue;
  const aiVector3D& q = keys[std::min(i + 1, count - 1)].mValue;
  return {p.x + a * (q.x - p.x), p.y + a * (q.y - p.y), p.z + a * (q.z - p.z)};
}

Eigen::Quaterniond slerp_rotation(const aiQuatKey* keys, unsigned count, double ticks) {
  const unsigned i = key_before(keys, count, ticks);
  const double a = key_weight(keys, count, i, ticks);
  const aiQuaternion& p = keys[i].mValue;
  const aiQuaternion& q = keys[std::min(i + 1, count - 1)].mValue;
  const Eigen::Quaterniond qp(p.w, p.x, p.y, p.z);
  const Eigen::Quaterniond qq(q.w, q.x, q.y, q.z);
  return qp.normalized().slerp(a, qq.normalized());
}

bool finite(const aiVector3D& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const aiQuaternion& q) {
  return std::isfinite(q.w) && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) &&
         q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z > 1e-12;
}

template <typename Key>
Status check_keys(const std::string& path, const aiNodeAnim& ch, const Key* keys, unsigned count,
                  const char* what) {
  for (unsigned k = 0; k < count; ++k) {
    if (!std::isfinite(keys[k].mTime) || (k > 0 && keys[k].mTime < keys[k - 1].mTime)) {
      return Error{path + ": node '" + ch.mNodeName.C_Str() + "': " + what + " key " +
                   std::to_string(k) + " has a time out of order"};
    }
    if (!finite(keys[k].mValue)) {
      return Error{path + ": node '" + ch.mNodeName.C_Str() + "': " + what + " key " +
                   std::to_string(k) + " is not a finite value"};
    }
  }
  return Ok{};
}

}  // namespace

Eigen::Matrix4d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  e << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return e;
}

Eigen::Quaterniond rotation_part(const Eigen::Matrix4d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.topLeftCorner<3, 3>(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  // A mirroring scale leaves a reflection: flip the weakest axis so that a rotation remains.
  if ((u * svd.matrixV().transpose()).determinant() < 0) u.col(2) *= -1;
  return Eigen::Quaterniond(u * svd.matrixV().transpose()).normalized();
}

Result<SceneSampler> SceneSampler::make(const std::string& path, const aiAnimation& anim,
                                        const std::vector<SceneNode>& nodes) {
  SceneSampler s;
  s.nodes_ = &nodes;
  if (anim.mTicksPerSecond > 0 && std::isfinite(anim.mTicksPerSecond))
    s.ticks_per_second_ = anim.mTicksPerSecond;
  std::map<std::string, const aiNodeAnim*> by_name;
  for (unsigned c = 0; c < anim.mNumChannels; ++c) {
    const aiNodeAnim* ch = anim.mChannels[c];
    Status ok = check_keys(path, *ch, ch->mPositionKeys, ch->mNumPositionKeys, "position");
    if (ok) ok = check_keys(path, *ch, ch->mRotationKeys, ch->mNumRotationKeys, "rotation");
    if (ok) ok = check_keys(path, *ch, ch->mScalingKeys, ch->mNumScalingKeys, "scaling");
    if (!ok) return ok.error();
    by_name.emplace(ch->mNodeName.C_Str(), ch);
  }
  s.channel_.assign(nodes.size(), nullptr);
  double first = INFINITY, last = -INFINITY;
  unsigned most = 0;
  double most_span = 0;
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const auto it = by_name.find(nodes[n].node->mName.C_Str());
    if (it == by_name.end()) continue;
    const aiNodeAnim* ch = it->second;
    s.channel_[n] = ch;
    for (const auto& [count, t0, t1] :
         {std::tuple{
              ch->mNumPositionKeys, ch->mNumPositionKeys ? ch->mPositionKeys[0].mTime : 0.0,
              ch->mNumPositionKeys ? ch->mPositionKeys[ch->mNumPositionKeys - 1].mTime : 0.0},
          std::tuple{
              ch->mNumRotationKeys, ch->mNumRotationKeys ? ch->mRotationKeys[0].mTime : 0.0,
              ch->mNumRotationKeys ? ch->mRotationKeys[ch->mNumRotationKeys - 1].mTime : 0.0}}) {
      if (count == 0) continue;
      first = std::min(first, t0);
      last = std::max(last, t1);
      if (count > most) most = count, most_span = t1 - t0;
    }
  }
  if (!(first <= last)) return Error{path + ": the animation has no keys on any node"};
  s.first_ = first / s.ticks_per_second_;
  s.last_ = last / s.ticks_per_second_;
  if (most > 1 && most_span > 0) {
    s.key_fps_ = (most - 1) * s.ticks_per_second_ / most_span;
    // Key times printed or stored with rounding: snap to the integer rate they round from.
    const double rounded = std::round(s.key_fps_);
    if (std::abs(s.key_fps_ - rounded) < 1e-4 * rounded) s.key_fps_ = rounded;
    s.key_frames_ = static_cast<std::size_t>(std::llround((s.last_ - s.first_) * s.key_fps_)) + 1;
  } else {
    s.key_fps_ = 30;
    s.key_frames_ = 1;
  }
  return s;
}

std::vector<Eigen::Matrix4d> SceneSampler::rest_globals() const {
  const std::vector<SceneNode>& nodes = *nodes_;
  std::vector<Eigen::Matrix4d> out(nodes.size());
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    const Eigen::Matrix4d local = to_eigen(nodes[n].node->mTransformation);
    out[n] = nodes[n].parent < 0 ? local : Eigen::Matrix4d(out[nodes[n].parent] * local);
  }
  return out;
}

void SceneSampler::globals_at(double seconds, std::vector<Eigen::Matrix4d>& out) const {
  const std::vector<SceneNode>& nodes = *nodes_;
  const double ticks = seconds * ticks_per_second_;
  out.resize(nodes.size());
  for (std::size_t n = 0; n < nodes.size(); ++n) {
    Eigen::Matrix4d local = to_eigen(nodes[n].node->mTransformation);
    if (const aiNodeAnim* ch = channel_[n]) {
      // A channel's missing component keeps the node's own (rest) value of it.
      Eigen::Affine3d rest(local);
      Eigen::Vector3d t = rest.translation();
      Eigen::Matrix3d r, sc;
      rest.computeRotationScaling(&r, &sc);
      Eigen::Quaterniond q(r);
      Eigen::Vector3d s = sc.diagonal();
      if (ch->mNumPositionKeys) t = lerp_vector(ch->mPositionKeys, ch->mNumPositionKeys, ticks);
      if (ch->mNumRotationKeys) q = slerp_rotation(ch->mRotationKeys, ch->mNumRotationKeys, ticks);
      if (ch->mNumScalingKeys) s = lerp_vector(ch->mScalingKeys, ch->mNumScalingKeys, ticks);
      local.setIdentity();
      local.topLeftCorner<3, 3>() = q.toRotationMatrix() * s.asDiagonal();
      local.topRightCorner<3, 1>() = t;
    }
    out[n] = nodes[n].parent < 0 ? local : Eigen::Matrix4d(out[nodes[n].parent] * local);
  }
}

}  // namespace posetree
