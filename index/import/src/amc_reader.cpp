#include "posetree/import/asf_amc_reader.h"

#include <unordered_map>

#include "posetree/core/text_input.h"
#include "posetree/import/bvh_reader.h"
#include "posetree/import/rotation.h"

namespace posetree {
namespace {

// Rotation and translation of one bone's dof values (rotations about fixed axes, in dof order).
void apply_dofs(const std::vector<AsfDof>& dofs, const double* v, double scale,
                Eigen::Matrix3d& rotation, Eigen::Vector3d& translation, double& extra_length) {
  rotation.setIdentity();
  translation.setZero();
  extra_length = 0;
  for (std::size_t i = 0; i < dofs.size(); ++i) {
    const int d = static_cast<int>(dofs[i]);
    if (dofs[i] == AsfDof::kL) {
      extra_length = v[i];
    } else if (d >= static_cast<int>(AsfDof::kRx)) {
      rotation = axis_rotation(d - static_cast<int>(AsfDof::kRx), v[i] * scale) * rotation;
    } else {
      translation[d] = v[i];
    }
  }
}

class AmcParser {
 public:
  AmcParser(const std::string& path, const AsfSkeleton& asf, double fps) : path_(path), asf_(asf) {
    clip_.source = path;
    clip_.format = "asf/amc";
    clip_.fps = fps;
    scale_ = asf.degrees ? kDegreesToRadians : 1.0;
    const std::size_t n = asf.bones.size();
    slot_.assign(n + 1, 0);
    std::size_t offset = asf.root_order.size();
    for (std::size_t b = 0; b < n; ++b) {
      slot_[b + 1] = offset;
      offset += asf.bones[b].dofs.size();
      lookup_[to_lower(asf.bones[b].name)] = static_cast<int>(b);
    }
    values_.assign(offset, 0);
    seen_.assign(n + 1, false);
    clip_.joint_names.push_back("root");
    clip_.parents.push_back(-1);
    for (const AsfBone& bone : asf.bones) {
      clip_.joint_names.push_back(bone.name);
      clip_.parents.push_back(bone.parent + 1);
    }
    for (std::size_t b = 0; b < n; ++b) {
      if (is_leaf(b)) {
        leaf_ends_.push_back(b);
        clip_.joint_names.push_back(asf.bones[b].name + "_end");
        clip_.parents.push_back(static_cast<int>(b) + 1);
      }
    }
    clip_.rest = frame_positions(true);
    clip_.rest_rotations = joint_rotations_;
  }

  Result<RawClip> parse(std::string_view text) {
    LineReader lines(text);
    std::string_view line;
    std::vector<std::string_view> tok;
    while (lines.next(line)) {
      split_tokens(strip_comment(line), tok);
      if (tok.empty()) continue;
      line_ = lines.number();
      if (tok[0].front() == ':') {
        if (iequals(tok[0], ":RADIANS")) scale_ = 1.0;
        if (iequals(tok[0], ":DEGREES")) scale_ = kDegreesToRadians;
        continue;
      }
      Status s = tok.size() == 1 ? frame_number(tok[0]) : bone_values(tok);
      if (!s) return s.error();
    }
    if (in_frame_) {
      Status s = end_frame();
      if (!s) return Error{s.error().message + " (truncated file?)"};
    }
    if (frames_ == 0) return Error{path_ + ": zero frames"};
    return std::move(clip_);
  }

 private:
  bool is_leaf(std::size_t b) const {
    for (const AsfBone& other : asf_.bones) {
      if (other.parent == static_cast<int>(b)) return false;
    }
    return true;
  }

  Error fail(const std::string& what) { return Error{where(path_, line_) + what}; }

  Status frame_number(std::string_view token) {
    Result<long long> n = parse_count(token, kMaxSourceFrames, path_, line_);
    if (!n) return Error{n.error().message + " (frame number)"};
    if (in_frame_) {
      Status s = end_frame();
      if (!s) return s;
      if (n.value() != number_ + 1) {
        return fail("frame " + std::string(token) + " follows frame " + std::to_string(number_) +
                    " (frames must be consecutive)");
      }
    }
    if (frames_ >= static_cast<std::size_t>(kMaxSourceFrames)) return fail("too many frames");
    number_ = n.value();
    in_frame_ = true;
    std::fill(seen_.begin(), seen_.end(), false);
    return Ok{};
  }

  Status bone_values(const std::vector<std::string_view>& tok) {
    if (!in_frame_) return fail("bone values before the first frame number");
    int b = -1;
    if (!iequals(tok[0], "root")) {
      const auto it = lookup_.find(to_lower(tok[0]));
      if (it == lookup_.end()) {
        return fail("unknown bone '" + std::string(tok[0]) + "' (not in " + asf_.path + ")");
      }
      b = it->second;
    }
    const std::size_t want = b < 0 ? asf_.root_order.size() : asf_.bones[b].dofs.size();
    if (tok.size() - 1 != want) {
      return fail("bone '" + std::string(tok[0]) + "' has " + std::to_string(tok.size() - 1) +
                  " values, its dof list in the ASF has " + std::to_string(want));
    }
    if (seen_[b + 1]) return fail("bone '" + std::string(tok[0]) + "' given twice in one frame");
    seen_[b + 1] = true;
    for (std::size_t i = 0; i < want; ++i) {
      Result<double> v = parse_finite(tok[i + 1], path_, line_);
      if (!v) return v.error();
      values_[slot_[b + 1] + i] = v.value();
    }
    return Ok{};
  }

  Status end_frame() {
    for (std::size_t b = 0; b < seen_.size(); ++b) {
      const bool needs = b == 0 ? !asf_.root_order.empty() : !asf_.bones[b - 1].dofs.empty();
      if (needs && !seen_[b]) {
        return fail("frame " + std::to_string(number_) + " lacks bone '" +
                    (b == 0 ? std::string("root") : asf_.bones[b - 1].name) + "'");
      }
    }
    const std::vector<Eigen::Vector3d> p = frame_positions(false);
    for (const Eigen::Vector3d& v : p)
      clip_.positions.insert(clip_.positions.end(), {v.x(), v.y(), v.z()});
    clip_.rotations.insert(clip_.rotations.end(), joint_rotations_.begin(), joint_rotations_.end());
    ++frames_;
    return Ok{};
  }

  // Forward kinematics of the current values (or of the rest pose).
  std::vector<Eigen::Vector3d> frame_positions(bool rest) {
    const std::size_t n = asf_.bones.size();
    std::vector<Eigen::Vector3d> out(clip_.joint_names.size());
    rotation_.resize(n);
    end_.resize(n);
    Eigen::Matrix3d m;
    Eigen::Vector3d t;
    double extra = 0;
    apply_dofs(asf_.root_order, values_.data(), scale_, m, t, extra);
    if (rest) m.setIdentity(), t.setZero();
    const Eigen::Matrix3d root_rotation = asf_.root_orientation * m;
    const Eigen::Vector3d root_position = asf_.root_position + t;
    out[0] = root_position;
    for (std::size_t b = 0; b < n; ++b) {
      const AsfBone& bone = asf_.bones[b];
      apply_dofs(bone.dofs, &values_[slot_[b + 1]], scale_, m, t, extra);
      if (rest) m.setIdentity(), t.setZero(), extra = 0;
      const Eigen::Matrix3d& parent = bone.parent < 0 ? root_rotation : rotation_[bone.parent];
      const Eigen::Vector3d& start = bone.parent < 0 ? root_position : end_[bone.parent];
      rotation_[b] = parent * bone.axis * m * bone.axis.transpose();
      end_[b] = start + rotation_[b] * (bone.direction * (bone.length + extra) + t);
      out[b + 1] = start;
    }
    for (std::size_t i = 0; i < leaf_ends_.size(); ++i) out[n + 1 + i] = end_[leaf_ends_[i]];
    // A joint (a bone's start) turns its children with the bone's rotation; an end with its bone's.
    joint_rotations_.resize(out.size());
    joint_rotations_[0] = Eigen::Quaterniond(root_rotation);
    for (std::size_t b = 0; b < n; ++b) joint_rotations_[b + 1] = Eigen::Quaterniond(rotation_[b]);
    for (std::size_t i = 0; i < leaf_ends_.size(); ++i)
      joint_rotations_[n + 1 + i] = joint_rotations_[leaf_ends_[i] + 1];
    return out;
  }

  const std::string& path_;
  const AsfSkeleton& asf_;
  RawClip clip_;
  double scale_ = 1;
  std::vector<std::size_t> slot_;  // first value of each of root, bone 0, bone 1, ...
  std::vector<double> values_;
  std::vector<bool> seen_;
  std::unordered_map<std::string, int> lookup_;
  std::vector<std::size_t> leaf_ends_;
  std::vector<Eigen::Matrix3d> rotation_;
  std::vector<Eigen::Vector3d> end_;
  std::vector<Eigen::Quaterniond> joint_rotations_;  // of the last frame_positions(), per joint
  std::size_t frames_ = 0;
  long long number_ = 0;
  bool in_frame_ = false;
  int line_ = 0;
};

}  // namespace

Result<RawClip> parse_amc(std::string_view text, const std::string& path, const AsfSkeleton& asf,
                          double fps) {
  return AmcParser(path, asf, fps).parse(text);
}

Result<RawClip> read_amc(const std::string& path, const AsfSkeleton& asf, double fps) {
  Result<std::string> text = read_text_file(path);
  if (!text) return text.error();
  return parse_amc(text.value(), path, asf, fps);
}

}  // namespace posetree
