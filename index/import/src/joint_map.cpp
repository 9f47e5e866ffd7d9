#include "posetree/import/joint_map.h"

#include <set>

#include "posetree/core/text_input.h"

namespace posetree {
namespace {

bool is_ancestor(const RawClip& clip, int ancestor, int joint) {
  for (int j = clip.parents[joint]; j >= 0; j = clip.parents[j]) {
    if (j == ancestor) return true;
  }
  return false;
}

}  // namespace

const std::array<JointNames, 3>& builtin_joint_maps() {
  static const std::array<JointNames, 3> maps = {{
      {"CMU ASF",
       {"root", "thorax", "lowerneck", "head", "lhumerus", "lradius", "lwrist", "rhumerus",
        "rradius", "rwrist", "lfemur", "ltibia", "lfoot", "rfemur", "rtibia", "rfoot"},
       {"lhipjoint", "lowerback", "upperback", "lclavicle"}},
      {"CMU Motionbuilder BVH",
       // Its thorax is collapsed (Spine1 and Neck coincide), so Spine stands for the chest.
       {"Hips", "Spine", "Neck", "Head", "LeftArm", "LeftForeArm", "LeftHand", "RightArm",
        "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg",
        "RightFoot"},
       {"LHipJoint", "LowerBack", "Neck1", "Spine1"}},
      {"CMU Daz BVH",
       {"hip", "chest", "neck", "head", "lShldr", "lForeArm", "lHand", "rShldr", "rForeArm",
        "rHand", "lThigh", "lShin", "lFoot", "rThigh", "rShin", "rFoot"},
       {"abdomen", "lButtock", "rCollar"}},
  }};
  return maps;
}

Result<JointNames> parse_joint_map(std::string_view text, const std::string& path) {
  JointNames map;
  map.origin = path;
  std::array<int, kJointCount> line_of{};
  LineReader lines(text);
  std::string_view line;
  while (lines.next(line)) {
    std::string_view body = strip_comment(line);
    const auto trim = [](std::string_view s) {
      while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
      while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
      return s;
    };
    body = trim(body);
    if (body.empty()) continue;
    const std::size_t eq = body.find('=');
    if (eq == std::string_view::npos) {
      return Error{where(path, lines.number()) + "expected 'joint = source_joint_name'"};
    }
    const std::string_view key = trim(body.substr(0, eq));
    const std::string_view value = trim(body.substr(eq + 1));
    const int j = joint_index(key);
    if (j < 0) {
      return Error{where(path, lines.number()) + "unknown joint '" + std::string(key) +
                   "' (the 16 joints are root, spine, neck, head, l_/r_shoulder, elbow, wrist, "
                   "hip, knee, ankle)"};
    }
    if (value.empty())
      return Error{where(path, lines.number()) + "no source joint for " + std::string(key)};
    if (line_of[j] != 0) {
      return Error{where(path, lines.number()) + std::string(key) + " is already mapped on line " +
                   std::to_string(line_of[j])};
    }
    line_of[j] = lines.number();
    map.names[j] = std::string(value);
  }
  std::string missing;
  for (int j = 0; j < kJointCount; ++j) {
    if (line_of[j] == 0) missing += (missing.empty() ? "" : ", ") + std::string(kJointNames[j]);
  }
  if (!missing.empty()) return Error{path + ": joint map does not give " + missing};
  return map;
}

Result<JointNames> read_joint_map_file(const std::string& path) {
  Result<std::string> text = read_text_file(path, 1 << 20);
  if (!text) return text.error();
  return parse_joint_map(text.value(), path);
}

// Checks that the chains of the 16-joint model run down the source hierarchy.
static Status check_structure(const RawClip& clip, const JointMap& map) {
  std::set<int> distinct(map.index.begin(), map.index.end());
  if (distinct.size() != kJointCount) {
    return Error{clip.source + ": joint map (" + map.origin + ") uses one source joint twice"};
  }
  static constexpr std::pair<int, int> kChains[] = {
      {kSpine, kNeck},       {kNeck, kHead},     {kSpine, kLShoulder},  {kSpine, kRShoulder},
      {kLShoulder, kLElbow}, {kLElbow, kLWrist}, {kRShoulder, kRElbow}, {kRElbow, kRWrist},
      {kLHip, kLKnee},       {kLKnee, kLAnkle},  {kRHip, kRKnee},       {kRKnee, kRAnkle}};
  for (const auto& [upper, lower] : kChains) {
    if (!is_ancestor(clip, map.index[upper], map.index[lower])) {
      return Error{clip.source + ": joint map (" + map.origin + "): " +
                   std::string(kJointNames[lower]) + " ('" + clip.joint_names[map.index[lower]] +
                   "') is not below " + std::string(kJointNames[upper]) + " ('" +
                   clip.joint_names[map.index[upper]] + "') in the hierarchy"};
    }
  }
  for (int j = 1; j < kJointCount; ++j) {
    if (!is_ancestor(clip, map.index[kRoot], map.index[j])) {
      return Error{clip.source + ": joint map (" + map.origin +
                   "): " + std::string(kJointNames[j]) + " is not below the root joint"};
    }
  }
  return Ok{};
}

static Result<JointMap> apply_names(const RawClip& clip, const JointNames& names) {
  JointMap map;
  map.origin = names.origin;
  std::string missing;
  for (int j = 0; j < kJointCount; ++j) {
    map.index[j] = clip.find_joint(names.names[j]);
    if (map.index[j] < 0) missing += (missing.empty() ? "'" : ", '") + names.names[j] + "'";
  }
  if (!missing.empty()) {
    return Error{clip.source + ": joint map " + names.origin +
                 " names joints the file lacks: " + missing};
  }
  return map;
}

// The first built-in map whose names and signature joints the clip has.
static Result<JointMap> builtin_map(const RawClip& clip) {
  for (const JointNames& builtin : builtin_joint_maps()) {
    bool fits = true;
    for (const std::string& name : builtin.signature) fits = fits && clip.find_joint(name) >= 0;
    if (!fits) continue;
    Result<JointMap> map = apply_names(clip, builtin);
    if (map) return map;
  }
  return Error{clip.source + ": no built-in joint map fits"};
}

Result<JointMap> resolve_joint_map(const RawClip& clip, const std::optional<JointNames>& user) {
  Result<JointMap> map = user ? apply_names(clip, *user) : builtin_map(clip);
  if (!user && !map) map = detect_joint_map(clip);
  if (!map) return map;
  Status s = check_structure(clip, map.value());
  if (!s) return s.error();
  return map;
}

}  // namespace posetree
