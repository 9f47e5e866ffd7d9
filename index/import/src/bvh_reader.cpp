#include "posetree/import/bvh_reader.h"

#include <cmath>

#include <Eigen/Geometry>

#include "posetree/core/text_input.h"
#include "posetree/import/rotation.h"

namespace posetree {
namespace {

struct Token {
  std::string_view text;
  int line = 0;
};

// The hierarchy's tokens, braces split off words; stops after the MOTION keyword.
class HierarchyTokens {
 public:
  HierarchyTokens(LineReader& lines) : lines_(lines) {}

  bool next(Token& token) {
    while (index_ >= tokens_.size()) {
      if (motion_seen_) return false;
      std::string_view line;
      if (!lines_.next(line)) return false;
      split_tokens(line, raw_);
      tokens_.clear();
      index_ = 0;
      for (std::string_view t : raw_) split_braces(t);
      for (const std::string_view& t : tokens_) {
        if (t == "MOTION") motion_seen_ = true;
      }
    }
    token = {tokens_[index_++], lines_.number()};
    return true;
  }
  int line() const { return lines_.number(); }

 private:
  void split_braces(std::string_view t) {
    std::size_t start = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '{' || t[i] == '}') {
        if (i > start) tokens_.push_back(t.substr(start, i - start));
        tokens_.push_back(t.substr(i, 1));
        start = i + 1;
      }
    }
    if (start < t.size()) tokens_.push_back(t.substr(start));
  }

  LineReader& lines_;
  std::vector<std::string_view> raw_;
  std::vector<std::string_view> tokens_;
  std::size_t index_ = 0;
  bool motion_seen_ = false;
};

bool parse_channel(std::string_view t, BvhChannel& c) {
  static constexpr std::pair<std::string_view, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXpos}, {"Yposition", BvhChannel::kYpos},
      {"Zposition", BvhChannel::kZpos}, {"Xrotation", BvhChannel::kXrot},
      {"Yrotation", BvhChannel::kYrot}, {"Zrotation", BvhChannel::kZrot}};
  for (const auto& [name, channel] : kNames) {
    if (iequals(t, name)) {
      c = channel;
      return true;
    }
  }
  return false;
}

class HierarchyParser {
 public:
  HierarchyParser(LineReader& lines, const std::string& path) : tokens_(lines), path_(path) {}

  Status parse(BvhFile& out) {
    Token t;
    if (!tokens_.next(t) || t.text != "HIERARCHY") {
      return fail(t.line ? t.line : 1, "expected HIERARCHY at the start of a BVH file");
    }
    if (!tokens_.next(t) || t.text != "ROOT") return fail(t.line, "expected ROOT");
    std::vector<int> stack;
    Status s = open_joint(out, -1, false, stack);
    if (!s) return s;
    while (!stack.empty()) {
      if (!tokens_.next(t)) return fail(tokens_.line(), "file ends inside the hierarchy");
      if (t.text == "}") {
        stack.pop_back();
      } else if (t.text == "OFFSET") {
        s = read_offset(out.joints[stack.back()]);
      } else if (t.text == "CHANNELS") {
        s = read_channels(out.joints[stack.back()], out.channel_count);
      } else if (t.text == "JOINT") {
        s = open_joint(out, stack.back(), false, stack);
      } else if (t.text == "End") {
        s = open_joint(out, stack.back(), true, stack);
      } else if (t.text == "ROOT") {
        s = fail(t.line, "a second ROOT inside a joint (only one skeleton per file is read)");
      } else {
        s = fail(t.line, "unexpected '" + std::string(t.text) + "' in the hierarchy");
      }
      if (!s) return s;
    }
    if (!tokens_.next(t)) return fail(tokens_.line(), "truncated: no MOTION section");
    if (t.text == "ROOT") return fail(t.line, "more than one ROOT (only one skeleton is read)");
    if (t.text != "MOTION") return fail(t.line, "expected MOTION after the hierarchy");
    if (out.channel_count == 0) return fail(t.line, "the hierarchy declares no channels");
    return Ok{};
  }

 private:
  Error fail(int line, const std::string& what) { return Error{where(path_, line) + what}; }

  Status open_joint(BvhFile& out, int parent, bool end_site, std::vector<int>& stack) {
    Token t;
    std::string name;
    int line = tokens_.line();
    if (end_site) {
      if (!tokens_.next(t) || t.text != "Site") return fail(t.line, "expected 'End Site'");
      name = out.joints[parent].name + "_end";
    }
    while (tokens_.next(t) && t.text != "{") {
      if (end_site) return fail(t.line, "expected '{' after End Site");
      if (t.text == "}" || t.text == "MOTION") return fail(t.line, "expected '{' after joint name");
      name += name.empty() ? std::string(t.text) : " " + std::string(t.text);
    }
    if (t.text != "{") return fail(tokens_.line(), "file ends inside the hierarchy");
    if (name.empty()) return fail(t.line, "joint without a name");
    if (stack.size() >= kBvhMaxDepth) return fail(t.line, "hierarchy nested too deeply");
    if (out.joints.size() >= kBvhMaxJoints) return fail(t.line, "too many joints");
    for (const BvhJoint& j : out.joints) {
      if (j.name == name) return fail(line, "duplicate joint name '" + name + "'");
    }
    BvhJoint joint;
    joint.name = name;
    joint.parent = parent;
    joint.end_site = end_site;
    out.joints.push_back(std::move(joint));
    stack.push_back(static_cast<int>(out.joints.size()) - 1);
    return Ok{};
  }

  Status read_offset(BvhJoint& joint) {
    for (int i = 0; i < 3; ++i) {
      Token t;
      if (!tokens_.next(t)) return fail(tokens_.line(), "file ends inside OFFSET");
      Result<double> v = parse_finite(t.text, path_, t.line);
      if (!v) return Error{v.error().message + " (OFFSET of joint '" + joint.name + "')"};
      joint.offset[i] = v.value();
    }
    return Ok{};
  }

  Status read_channels(BvhJoint& joint, std::size_t& total) {
    Token t;
    if (joint.end_site) return fail(tokens_.line(), "an End Site cannot have CHANNELS");
    if (!joint.channels.empty())
      return fail(tokens_.line(), "CHANNELS given twice for " + joint.name);
    if (!tokens_.next(t)) return fail(tokens_.line(), "file ends inside CHANNELS");
    Result<long long> n = parse_count(t.text, 6, path_, t.line);
    if (!n) return Error{n.error().message + " (CHANNELS of joint '" + joint.name + "')"};
    for (long long i = 0; i < n.value(); ++i) {
      BvhChannel c;
      if (!tokens_.next(t)) return fail(tokens_.line(), "file ends inside CHANNELS");
      if (!parse_channel(t.text, c)) {
        return fail(t.line, "unknown channel '" + std::string(t.text) + "' for joint '" +
                                joint.name + "' (CHANNELS says " + std::to_string(n.value()) + ")");
      }
      for (BvhChannel seen : joint.channels) {
        if (seen == c) return fail(t.line, "channel repeated for joint '" + joint.name + "'");
      }
      joint.channels.push_back(c);
    }
    total += joint.channels.size();
    return Ok{};
  }

  HierarchyTokens tokens_;
  const std::string& path_;
};

// Reads "Frames: N" and "Frame Time: t" (colon attached or not).
Status parse_motion_header(LineReader& lines, const std::string& path, BvhFile& out) {
  std::vector<std::string_view> tokens;
  std::string_view line;
  auto next_nonblank = [&]() {
    while (lines.next(line)) {
      split_tokens(line, tokens);
      if (!tokens.empty()) return true;
    }
    return false;
  };
  if (!next_nonblank()) return Error{where(path, lines.number()) + "truncated: no 'Frames:' line"};
  if (tokens.size() < 2 ||
      !(tokens[0] == "Frames:" || (tokens[0] == "Frames" && tokens.size() == 3))) {
    return Error{where(path, lines.number()) + "expected 'Frames: N'"};
  }
  Result<long long> frames = parse_count(tokens.back(), kMaxSourceFrames, path, lines.number());
  if (!frames) return Error{frames.error().message + " (Frames)"};
  if (frames.value() == 0) return Error{where(path, lines.number()) + "zero frames"};
  out.frame_count = static_cast<std::size_t>(frames.value());
  if (!next_nonblank()) {
    return Error{where(path, lines.number()) + "truncated: no 'Frame Time:' line"};
  }
  if (tokens.size() < 2 || tokens[0] != "Frame" ||
      !(tokens[1] == "Time:" || (tokens[1] == "Time" && tokens.size() == 4))) {
    return Error{where(path, lines.number()) + "expected 'Frame Time: seconds'"};
  }
  Result<double> dt = parse_finite(tokens.back(), path, lines.number());
  if (!dt) return Error{dt.error().message + " (Frame Time)"};
  if (dt.value() < kMinFrameTime || dt.value() > kMaxFrameTime) {
    return Error{where(path, lines.number()) + "absurd Frame Time " + std::string(tokens.back()) +
                 " s (accepted: 0.0001 to 1)"};
  }
  out.frame_time = dt.value();
  return Ok{};
}

Status parse_frames(LineReader& lines, std::size_t remaining_bytes, const std::string& path,
                    BvhFile& out) {
  const std::size_t c = out.channel_count;
  // A claimed count larger than the bytes left could hold must not drive the allocation.
  const std::size_t can_hold = remaining_bytes / (2 * c) + 1;
  out.values.reserve(std::min(out.frame_count, can_hold) * c);
  std::vector<std::string_view> tokens;
  std::string_view line;
  std::size_t frame = 0;
  while (frame < out.frame_count) {
    if (!lines.next(line)) {
      return Error{path + ": truncated: 'Frames:' says " + std::to_string(out.frame_count) +
                   " but the file ends after " + std::to_string(frame) + " frames (line " +
                   std::to_string(lines.number()) + ")"};
    }
    split_tokens(line, tokens);
    if (tokens.empty()) continue;
    if (tokens.size() != c) {
      return Error{where(path, lines.number()) + "frame " + std::to_string(frame) + " has " +
                   std::to_string(tokens.size()) + " values, the hierarchy declares " +
                   std::to_string(c) + " channels"};
    }
    for (std::string_view t : tokens) {
      Result<double> v = parse_finite(t, path, lines.number());
      if (!v) return Error{v.error().message + " (frame " + std::to_string(frame) + ")"};
      out.values.push_back(v.value());
    }
    ++frame;
  }
  if (!lines.only_whitespace_left()) {
    return Error{where(path, lines.number() + 1) + "more frame lines than 'Frames: " +
                 std::to_string(out.frame_count) + "' declares"};
  }
  return Ok{};
}

}  // namespace

Result<BvhFile> parse_bvh(std::string_view text, const std::string& path) {
  BvhFile out;
  LineReader lines(text);
  HierarchyParser hierarchy(lines, path);
  Status s = hierarchy.parse(out);
  if (!s) return s.error();
  s = parse_motion_header(lines, path, out);
  if (!s) return s.error();
  s = parse_frames(lines, text.size(), path, out);
  if (!s) return s.error();
  return out;
}

RawClip bvh_to_raw_clip(const BvhFile& bvh, const std::string& path) {
  RawClip clip;
  clip.source = path;
  clip.format = "bvh";
  clip.fps = 1.0 / bvh.frame_time;
  // Frame times are printed to ~7 digits (.0083333): snap to the integer rate they round from.
  const double rounded = std::round(clip.fps);
  if (std::abs(clip.fps - rounded) < 1e-4 * rounded) clip.fps = rounded;
  const std::size_t n = bvh.joints.size();
  for (const BvhJoint& j : bvh.joints) {
    clip.joint_names.push_back(j.name);
    clip.parents.push_back(j.parent);
  }
  clip.rest.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const int p = bvh.joints[j].parent;
    clip.rest[j] = bvh.joints[j].offset + (p < 0 ? Eigen::Vector3d::Zero() : clip.rest[p]);
  }
  clip.positions.resize(bvh.frame_count * n * 3);
  clip.rest_rotations.assign(n, Eigen::Quaterniond::Identity());
  clip.rotations.resize(bvh.frame_count * n);
  std::vector<Eigen::Matrix3d> rotation(n);
  std::vector<Eigen::Vector3d> position(n);
  for (std::size_t f = 0; f < bvh.frame_count; ++f) {
    const double* v = &bvh.values[f * bvh.channel_count];
    for (std::size_t j = 0; j < n; ++j) {
      const BvhJoint& joint = bvh.joints[j];
      Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
      // Position channels replace the offset's components (the common exporters' reading).
      Eigen::Vector3d translation = joint.offset;
      for (BvhChannel c : joint.channels) {
        const double value = *v++;
        const int axis = static_cast<int>(c) % 3;
        if (c >= BvhChannel::kXrot) {
          local = local * axis_rotation(axis, value * kDegreesToRadians);
        } else {
          translation[axis] = value;
        }
      }
      if (joint.parent < 0) {
        rotation[j] = local;
        position[j] = translation;
      } else {
        rotation[j] = rotation[joint.parent] * local;
        position[j] = position[joint.parent] + rotation[joint.parent] * translation;
      }
      clip.rotations[f * n + j] = Eigen::Quaterniond(rotation[j]);
      double* out = &clip.positions[3 * (f * n + j)];
      out[0] = position[j].x();
      out[1] = position[j].y();
      out[2] = position[j].z();
    }
  }
  return clip;
}

Result<RawClip> read_bvh(const std::string& path) {
  Result<std::string> text = read_text_file(path);
  if (!text) return text.error();
  Result<BvhFile> bvh = parse_bvh(text.value(), path);
  if (!bvh) return bvh.error();
  return bvh_to_raw_clip(bvh.value(), path);
}

}  // namespace posetree
