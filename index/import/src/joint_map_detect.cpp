// Auto-detection of the 16 joints from common joint names (Mixamo, Motionbuilder, Daz, CMU, ...).
#include <cctype>
#include <string_view>
#include <vector>

#include "posetree/import/joint_map.h"

namespace posetree {
namespace {

enum Side { kNoSide = 0, kLeft = 1, kRight = 2 };

struct NameParts {
  Side side = kNoSide;
  std::string part;  // lowercase words without side, digits or rig prefixes: "upleg", "forearm"
};

// Name keys for each joint, most specific first; side joints list the keys after the side.
struct JointKeys {
  int joint;
  Side side;
  std::vector<std::string_view> keys;
};

const std::vector<JointKeys>& joint_keys() {
  static const std::vector<std::string_view> kHip = {"upleg", "upperleg", "thigh", "femur", "hip"};
  static const std::vector<std::string_view> kKnee = {"leg",  "lowerleg", "loleg", "shin",
                                                      "knee", "calf",     "tibia"};
  static const std::vector<std::string_view> kAnkle = {"foot", "ankle"};
  static const std::vector<std::string_view> kShoulder = {"upperarm", "uparm",   "arm",
                                                          "shldr",    "humerus", "shoulder"};
  static const std::vector<std::string_view> kElbow = {"forearm", "lowerarm", "loarm", "elbow",
                                                       "radius"};
  static const std::vector<std::string_view> kWrist = {"hand", "wrist"};
  static const std::vector<JointKeys> keys = {
      {kRoot, kNoSide, {"hips", "hip", "pelvis", "root", "waist"}},
      {kNeck, kNoSide, {"neck", "lowerneck"}},
      {kHead, kNoSide, {"head"}},
      {kLShoulder, kLeft, kShoulder},
      {kLElbow, kLeft, kElbow},
      {kLWrist, kLeft, kWrist},
      {kRShoulder, kRight, kShoulder},
      {kRElbow, kRight, kElbow},
      {kRWrist, kRight, kWrist},
      {kLHip, kLeft, kHip},
      {kLKnee, kLeft, kKnee},
      {kLAnkle, kLeft, kAnkle},
      {kRHip, kRight, kHip},
      {kRKnee, kRight, kKnee},
      {kRAnkle, kRight, kAnkle},
  };
  return keys;
}

bool is_side_key(std::string_view word) {
  for (const JointKeys& jk : joint_keys()) {
    if (jk.side == kNoSide) continue;
    for (std::string_view k : jk.keys) {
      if (k == word) return true;
    }
  }
  return false;
}

// Splits "mixamorig:LeftUpLeg" into {left, "upleg"}; "lShldr" into {left, "shldr"}.
NameParts split_name(const std::string& name) {
  std::string_view s = name;
  const std::size_t ns = s.find_last_of(":|");
  if (ns != std::string_view::npos) s.remove_prefix(ns + 1);
  std::vector<std::string> words;
  std::string word;
  auto flush = [&]() {
    if (!word.empty()) words.push_back(word), word.clear();
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (!std::isalnum(c)) {
      flush();
      continue;
    }
    if (!word.empty()) {
      const auto prev = static_cast<unsigned char>(s[i - 1]);
      const bool next_lower =
          i + 1 < s.size() && std::islower(static_cast<unsigned char>(s[i + 1]));
      const bool camel =
          std::isupper(c) && (std::islower(prev) || (std::isupper(prev) && next_lower));
      const bool digit_edge = (std::isdigit(c) != 0) != (std::isdigit(prev) != 0);
      if (camel || digit_edge) flush();
    }
    word.push_back(static_cast<char>(std::tolower(c)));
  }
  flush();
  NameParts parts;
  static constexpr std::string_view kRigPrefixes[] = {"bip", "mixamorig", "def", "ctrl", "jnt"};
  std::size_t first = 0;
  while (first < words.size()) {
    bool prefix = std::isdigit(static_cast<unsigned char>(words[first][0])) != 0;
    for (std::string_view p : kRigPrefixes) prefix = prefix || words[first] == p;
    if (!prefix) break;
    ++first;
  }
  for (std::size_t i = first; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (parts.side == kNoSide && (w == "left" || w == "l")) {
      parts.side = kLeft;
    } else if (parts.side == kNoSide && (w == "right" || w == "r")) {
      parts.side = kRight;
    } else if (!std::isdigit(static_cast<unsigned char>(w[0]))) {
      parts.part += w;  // numbering ("Spine1", "neck_01") does not change what a joint is
    }
  }
  // "lfemur", "rhumerus": a side letter glued to a known limb word.
  if (parts.side == kNoSide && parts.part.size() > 1 &&
      (parts.part[0] == 'l' || parts.part[0] == 'r') && is_side_key(parts.part.substr(1))) {
    parts.side = parts.part[0] == 'l' ? kLeft : kRight;
    parts.part.erase(0, 1);
  }
  return parts;
}

int depth(const RawClip& clip, int j) {
  int d = 0;
  for (int p = clip.parents[j]; p >= 0; p = clip.parents[p]) ++d;
  return d;
}

// The joint matching the most specific key; among equals, the one nearest the root.
int find_by_keys(const RawClip& clip, const std::vector<NameParts>& parts, const JointKeys& jk) {
  for (std::string_view key : jk.keys) {
    int best = -1;
    for (std::size_t j = 0; j < parts.size(); ++j) {
      if (parts[j].side != jk.side || parts[j].part != key) continue;
      if (best < 0 || depth(clip, static_cast<int>(j)) < depth(clip, best))
        best = static_cast<int>(j);
    }
    if (best >= 0) return best;
  }
  return -1;
}

int common_ancestor(const RawClip& clip, int a, int b) {
  for (int x = a; x >= 0; x = clip.parents[x]) {
    for (int y = b; y >= 0; y = clip.parents[y]) {
      if (x == y) return x;
    }
  }
  return -1;
}

// The chest: where the two arms' chains meet (robust to any number of spine joints).
int find_chest(const RawClip& clip, const std::vector<NameParts>& parts, const JointMap& map) {
  const int ls = map.index[kLShoulder];
  const int rs = map.index[kRShoulder];
  if (ls >= 0 && rs >= 0) {
    int chest = common_ancestor(clip, ls, rs);
    if (chest >= 0 && chest == map.index[kNeck]) chest = clip.parents[chest];
    // A chest that coincides with the neck at rest (a collapsed thorax) gives no direction.
    const int neck = map.index[kNeck];
    while (chest > 0 && neck >= 0 && (clip.rest[neck] - clip.rest[chest]).norm() < 1e-9) {
      chest = clip.parents[chest];
    }
    if (chest >= 0 && chest != map.index[kRoot]) return chest;
  }
  const JointKeys chest_keys = {kSpine, kNoSide, {"chest", "upperchest", "thorax", "spine"}};
  return find_by_keys(clip, parts, chest_keys);
}

}  // namespace

Result<JointMap> detect_joint_map(const RawClip& clip) {
  std::vector<NameParts> parts;
  for (const std::string& name : clip.joint_names) parts.push_back(split_name(name));
  JointMap map;
  map.origin = "auto";
  map.index.fill(-1);
  for (const JointKeys& jk : joint_keys()) map.index[jk.joint] = find_by_keys(clip, parts, jk);
  if (map.index[kRoot] < 0) map.index[kRoot] = 0;  // the hierarchy's own root
  map.index[kSpine] = find_chest(clip, parts, map);
  std::string missing;
  for (int j = 0; j < kJointCount; ++j) {
    if (map.index[j] < 0) missing += (missing.empty() ? "" : ", ") + std::string(kJointNames[j]);
  }
  if (!missing.empty()) {
    std::string names;
    for (std::size_t j = 0; j < clip.joint_names.size() && j < 60; ++j) {
      names += (j ? ", " : "") + clip.joint_names[j];
    }
    if (clip.joint_names.size() > 60) names += ", ...";
    return Error{clip.source + ": cannot place joints " + missing +
                 " of the 16-joint model (no built-in map fits and auto-detection found no "
                 "matching names); the file's joints are: " +
                 names + ". Give a map with --joint-map FILE (format in README)."};
  }
  return map;
}

}  // namespace posetree
