// What an index holds, as typed data: the builder fills IndexContents, readers get an IndexView.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/core/unrooted_tree.h"
#include "posetree/format/clip_mirrors.h"
#include "posetree/format/clip_tags.h"
#include "posetree/format/code_lists.h"
#include "posetree/format/hierarchy_section.h"
#include "posetree/format/index_file.h"
#include "posetree/format/quantized_codes.h"

namespace posetree {

constexpr int kCodeDimension = 128;

struct IndexContents {
  std::string metadata_json;                // build parameters, tool version, build id, ...
  std::vector<ClipRecord> clips;            // tile the frames in order
  std::vector<float> poses;                 // N x 16 x 3
  std::vector<std::int32_t> frame_cluster;  // N: index into exemplars of each frame's exemplar
  std::vector<std::int64_t> exemplars;      // K sorted frame indices (level 0)
  // Levels 1..T above them, when one tree over K leaves would be too large to browse; empty
  // for an index of one level.
  std::vector<IndexLevel> levels;
  // The top tree: leaves 0..K-1 are the exemplars in order, or with levels, the top level's.
  UnrootedTree tree;
  std::vector<float> codes;        // N x 128, or empty before the encoder stage
  std::string encoder;             // the encoder's model file bytes, or empty
  CodeLists code_lists;            // KNN's inverted file, or empty (list_start)
  QuantizedCodes quantized_codes;  // the codes' 8-bit copy, or empty (codes)
  ClipTags clip_tags;              // each clip's tags, or empty (names)
  ClipMirrors clip_mirrors;        // which clips mirror which, or empty (--mirror off)
};

// Whether an index may hold `exemplars` exemplars (at most kMaxIndexExemplars); the builder asks
// as soon as the abstraction stage ends, before the tree stage's work.
Status check_exemplar_count(std::int64_t exemplars);

// The sections of `contents` (no leaf edge-count matrix: O(frames + K)); encode_index writes
// them as version 2, or 3 with levels.
Result<std::vector<IndexSection>> encode_contents(const IndexContents& contents);

// One clip of the table, pointing into the mapped file.
struct ClipView {
  std::string_view name;
  std::string_view source;
  std::int64_t first_frame = 0;
  std::int64_t frame_count = 0;
  double fps = 0;
};

// Typed, validated views into a MappedIndex (which must outlive it): every count is checked
// against the others (clips tile the poses, labels point at exemplars, the tree has K leaves).
// Versions 1 and 2 are read; a version-1 file's edge-count matrix must equal the tree's edge
// counts, so readers compute them from the tree for either version.
class IndexView {
 public:
  static Result<IndexView> from(const MappedIndex& index);

  std::int64_t frame_count() const { return frames_; }
  std::int64_t exemplar_count() const { return exemplar_count_; }
  std::string_view metadata_json() const { return metadata_; }
  const std::vector<ClipView>& clips() const { return clips_; }
  const float* pose(std::int64_t frame) const { return poses_ + frame * kPoseFloats; }
  std::int32_t cluster_of(std::int64_t frame) const;  // index into the exemplars
  std::int64_t exemplar_frame(std::int32_t exemplar) const;
  const std::int64_t* exemplar_frames() const {
    return reinterpret_cast<const std::int64_t*>(exemplars_);  // 64-byte aligned section
  }
  // Levels 1..T (levels()[k - 1] is level k), empty for an index of one level.
  const std::vector<HierarchyLevelView>& levels() const { return levels_; }
  // The top tree (over level 0's exemplars, or the top level's).
  const UnrootedTree& tree() const { return tree_; }
  bool has_codes() const { return codes_ != nullptr; }
  const float* code(std::int64_t frame) const { return codes_ + frame * kCodeDimension; }
  std::string_view encoder() const { return encoder_; }
  // KNN's inverted file over the codes, or nullptr when the index has none.
  const CodeListsView* code_lists() const { return has_code_lists_ ? &code_lists_ : nullptr; }
  // The codes' 8-bit copy, or nullptr when the index has none.
  const QuantizedCodesView* quantized_codes() const {
    return has_quantized_codes_ ? &quantized_codes_ : nullptr;
  }
  // Each clip's tags, or nullptr when the index has none.
  const ClipTagsView* clip_tags() const { return has_clip_tags_ ? &clip_tags_ : nullptr; }
  // Which clips mirror which, or nullptr when the index has no mirrors.
  const ClipMirrorsView* clip_mirrors() const {
    return has_clip_mirrors_ ? &clip_mirrors_ : nullptr;
  }

 private:
  std::int64_t frames_ = 0;
  std::int64_t exemplar_count_ = 0;
  std::string_view metadata_;
  std::vector<ClipView> clips_;
  const float* poses_ = nullptr;
  const unsigned char* frame_cluster_ = nullptr;
  const unsigned char* exemplars_ = nullptr;
  std::vector<HierarchyLevelView> levels_;
  UnrootedTree tree_;
  const float* codes_ = nullptr;
  std::string_view encoder_;
  CodeListsView code_lists_;
  bool has_code_lists_ = false;
  QuantizedCodesView quantized_codes_;
  bool has_quantized_codes_ = false;
  ClipTagsView clip_tags_;
  bool has_clip_tags_ = false;
  ClipMirrorsView clip_mirrors_;
  bool has_clip_mirrors_ = false;
};

}  // namespace posetree
