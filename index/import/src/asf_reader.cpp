#include "posetree/import/asf_amc_reader.h"

#include <Eigen/Geometry>

#include "posetree/core/text_input.h"
#include "posetree/import/rotation.h"

namespace posetree {
namespace {

bool parse_dof(std::string_view t, AsfDof& dof) {
  static constexpr std::pair<std::string_view, AsfDof> kNames[] = {
      {"tx", AsfDof::kTx}, {"ty", AsfDof::kTy}, {"tz", AsfDof::kTz}, {"rx", AsfDof::kRx},
      {"ry", AsfDof::kRy}, {"rz", AsfDof::kRz}, {"l", AsfDof::kL}};
  for (const auto& [name, d] : kNames) {
    if (iequals(t, name)) {
      dof = d;
      return true;
    }
  }
  return false;
}

// Rotations about fixed axes applied in the order the letters are written ("XYZ": x first).
Result<Eigen::Matrix3d> euler_in_order(std::string_view order, const double* values, double scale,
                                       const std::string& path, int line) {
  if (order.size() != 3) return Error{where(path, line) + "rotation order must be 3 letters"};
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) {
    const char c = static_cast<char>(std::toupper(static_cast<unsigned char>(order[i])));
    if (c < 'X' || c > 'Z') {
      return Error{where(path, line) + "bad rotation order '" + std::string(order) + "'"};
    }
    r = axis_rotation(c - 'X', values[i] * scale) * r;
  }
  return r;
}

struct PendingAxis {
  double values[3] = {0, 0, 0};
  std::string order = "XYZ";
  int line = 0;
};

class AsfParser {
 public:
  AsfParser(std::string_view text, const std::string& path) : lines_(text), path_(path) {
    asf_.path = path;
  }

  Result<AsfSkeleton> parse() {
    std::string section;
    std::string_view line;
    while (lines_.next(line)) {
      split_tokens(strip_comment(line), tok_);
      if (tok_.empty()) continue;
      Status s = Ok{};
      if (tok_[0].front() == ':') {
        section = to_lower(tok_[0]);
        s = keyword_line(section);
      } else if (section == ":units") {
        s = units_line();
      } else if (section == ":root") {
        s = root_line();
      } else if (section == ":bonedata") {
        s = bone_line();
      } else if (section == ":hierarchy") {
        s = hierarchy_line();
      }
      if (!s) return s.error();
    }
    if (in_bone_) return fail("file ends inside a bone's begin/end block");
    if (!hierarchy_done_) return fail("truncated or incomplete: no complete :hierarchy section");
    Status s = finish();
    if (!s) return s.error();
    return std::move(asf_);
  }

 private:
  Error fail(const std::string& what) { return Error{where(path_, lines_.number()) + what}; }

  Result<double> number(std::size_t i) {
    if (i >= tok_.size()) return Error{where(path_, lines_.number()) + "missing value"};
    return parse_finite(tok_[i], path_, lines_.number());
  }

  Status vector3(std::size_t first, double out[3]) {
    for (int k = 0; k < 3; ++k) {
      Result<double> v = number(first + k);
      if (!v) return v.error();
      out[k] = v.value();
    }
    return Ok{};
  }

  Status keyword_line(const std::string& key) {
    if (key == ":units" || key == ":root" || key == ":bonedata" || key == ":hierarchy" ||
        key == ":documentation" || key == ":version" || key == ":name" || key == ":skin") {
      return Ok{};
    }
    return fail("unknown ASF keyword '" + std::string(tok_[0]) + "'");
  }

  Status units_line() {
    if (iequals(tok_[0], "length")) {
      Result<double> v = number(1);
      if (!v) return v.error();
      if (v.value() <= 0) return fail("units length must be positive");
      asf_.length_unit = v.value();
    } else if (iequals(tok_[0], "angle")) {
      if (tok_.size() < 2) return fail("units angle needs 'deg' or 'rad'");
      if (iequals(tok_[1], "deg")) {
        asf_.degrees = true;
      } else if (iequals(tok_[1], "rad")) {
        asf_.degrees = false;
      } else {
        return fail("units angle must be 'deg' or 'rad', not '" + std::string(tok_[1]) + "'");
      }
    }
    return Ok{};
  }

  Status root_line() {
    if (iequals(tok_[0], "order")) {
      asf_.root_order.clear();
      for (std::size_t i = 1; i < tok_.size(); ++i) {
        AsfDof d;
        if (!parse_dof(tok_[i], d) || d == AsfDof::kL) {
          return fail("bad root order token '" + std::string(tok_[i]) + "'");
        }
        asf_.root_order.push_back(d);
      }
    } else if (iequals(tok_[0], "axis")) {
      if (tok_.size() < 2) return fail("root axis needs an order such as XYZ");
      root_axis_.order = std::string(tok_[1]);
      root_axis_.line = lines_.number();
    } else if (iequals(tok_[0], "position")) {
      double p[3];
      Status s = vector3(1, p);
      if (!s) return s;
      asf_.root_position = {p[0], p[1], p[2]};
    } else if (iequals(tok_[0], "orientation")) {
      Status s = vector3(1, root_axis_.values);
      if (!s) return s;
      root_axis_.line = lines_.number();
    }
    return Ok{};
  }

  Status bone_line() {
    const std::string_view key = tok_[0];
    if (iequals(key, "begin")) {
      if (in_bone_) return fail("'begin' inside a bone block");
      if (asf_.bones.size() >= kAsfMaxBones) return fail("too many bones");
      in_bone_ = true;
      asf_.bones.emplace_back();
      bone_axes_.emplace_back();
      bone_lines_.push_back(lines_.number());
      return Ok{};
    }
    if (!in_bone_) return fail("'" + std::string(key) + "' outside a bone's begin/end block");
    AsfBone& bone = asf_.bones.back();
    if (iequals(key, "end")) {
      in_bone_ = false;
      if (bone.name.empty()) return fail("bone without a name");
      for (std::size_t i = 0; i + 1 < asf_.bones.size(); ++i) {
        if (iequals(asf_.bones[i].name, bone.name))
          return fail("duplicate bone '" + bone.name + "'");
      }
      return Ok{};
    }
    if (iequals(key, "name")) {
      if (tok_.size() < 2) return fail("bone name missing");
      if (iequals(tok_[1], "root")) return fail("a bone cannot be named 'root'");
      bone.name = std::string(tok_[1]);
    } else if (iequals(key, "direction")) {
      double d[3];
      Status s = vector3(1, d);
      if (!s) return s;
      bone.direction = {d[0], d[1], d[2]};
      const double norm = bone.direction.norm();
      if (norm < 1e-12 && bone.length > 0) return fail("bone direction is zero");
      if (norm > 0) bone.direction /= norm;
    } else if (iequals(key, "length")) {
      Result<double> v = number(1);
      if (!v) return v.error();
      if (v.value() < 0) return fail("negative bone length");
      bone.length = v.value();
    } else if (iequals(key, "axis")) {
      PendingAxis& axis = bone_axes_.back();
      Status s = vector3(1, axis.values);
      if (!s) return s;
      if (tok_.size() >= 5) axis.order = std::string(tok_[4]);
      axis.line = lines_.number();
    } else if (iequals(key, "dof")) {
      bone.dofs.clear();
      for (std::size_t i = 1; i < tok_.size(); ++i) {
        AsfDof d;
        if (!parse_dof(tok_[i], d)) return fail("unknown dof '" + std::string(tok_[i]) + "'");
        bone.dofs.push_back(d);
      }
    }
    return Ok{};  // id, limits, bodymass, cofmass: not needed for positions
  }

  Status hierarchy_line() {
    if (iequals(tok_[0], "begin")) return Ok{};
    if (iequals(tok_[0], "end")) {
      hierarchy_done_ = true;
      return Ok{};
    }
    links_.push_back({std::vector<std::string>(tok_.begin(), tok_.end()), lines_.number()});
    return Ok{};
  }

  // Orders bones parent-first from the root, computes axis matrices.
  Status finish() {
    const double scale = asf_.degrees ? kDegreesToRadians : 1.0;
    if (asf_.root_order.empty()) return Error{path_ + ": :root has no 'order' line"};
    Result<Eigen::Matrix3d> orient =
        euler_in_order(root_axis_.order, root_axis_.values, scale, path_, root_axis_.line);
    if (!orient) return orient.error();
    asf_.root_orientation = orient.value();
    const std::size_t n = asf_.bones.size();
    std::vector<int> parent(n, -2);  // -2: not yet attached; -1: child of root
    for (const auto& [names, line] : links_) {
      int p = -1;
      if (!iequals(names[0], "root")) {
        p = asf_.find_bone(names[0]);
        if (p < 0)
          return Error{where(path_, line) + "unknown bone '" + names[0] + "' in :hierarchy"};
      }
      for (std::size_t i = 1; i < names.size(); ++i) {
        const int c = asf_.find_bone(names[i]);
        if (c < 0)
          return Error{where(path_, line) + "unknown bone '" + names[i] + "' in :hierarchy"};
        if (parent[c] != -2)
          return Error{where(path_, line) + "bone '" + names[i] + "' has two parents"};
        parent[c] = p;
      }
    }
    // Breadth-first from the root: parents precede children, unattached bones are errors.
    std::vector<int> order;
    std::vector<int> frontier = {-1};
    while (!frontier.empty()) {
      std::vector<int> next;
      for (int p : frontier) {
        for (std::size_t b = 0; b < n; ++b) {
          if (parent[b] == p) {
            order.push_back(static_cast<int>(b));
            next.push_back(static_cast<int>(b));
          }
        }
      }
      frontier.swap(next);
    }
    if (order.size() != n) {
      for (std::size_t b = 0; b < n; ++b) {
        if (std::find(order.begin(), order.end(), static_cast<int>(b)) == order.end()) {
          return Error{where(path_, bone_lines_[b]) + "bone '" + asf_.bones[b].name +
                       "' is not connected to the root in :hierarchy"};
        }
      }
    }
    std::vector<int> new_index(n);
    for (std::size_t i = 0; i < n; ++i) new_index[order[i]] = static_cast<int>(i);
    std::vector<AsfBone> sorted;
    for (std::size_t i = 0; i < n; ++i) {
      const int b = order[i];
      AsfBone bone = asf_.bones[b];
      bone.parent = parent[b] < 0 ? -1 : new_index[parent[b]];
      Result<Eigen::Matrix3d> axis = euler_in_order(bone_axes_[b].order, bone_axes_[b].values,
                                                    scale, path_, bone_axes_[b].line);
      if (!axis) return axis.error();
      bone.axis = axis.value();
      sorted.push_back(std::move(bone));
    }
    asf_.bones = std::move(sorted);
    return Ok{};
  }

  LineReader lines_;
  const std::string& path_;
  AsfSkeleton asf_;
  std::vector<std::string_view> tok_;
  PendingAxis root_axis_;
  std::vector<PendingAxis> bone_axes_;
  std::vector<int> bone_lines_;
  std::vector<std::pair<std::vector<std::string>, int>> links_;
  bool in_bone_ = false;
  bool hierarchy_done_ = false;
};

}  // namespace

int AsfSkeleton::find_bone(std::string_view name) const {
  for (std::size_t i = 0; i < bones.size(); ++i) {
    if (iequals(bones[i].name, name)) return static_cast<int>(i);
  }
  return -1;
}

Result<AsfSkeleton> parse_asf(std::string_view text, const std::string& path) {
  return AsfParser(text, path).parse();
}

Result<AsfSkeleton> read_asf(const std::string& path) {
  Result<std::string> text = read_text_file(path);
  if (!text) return text.error();
  return parse_asf(text.value(), path);
}

}  // namespace posetree
