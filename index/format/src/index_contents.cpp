#include "posetree/format/index_contents.h"

#include <cmath>
#include <cstring>

#include "posetree/core/tree_preorder.h"
#include "section_bytes.h"

namespace posetree {
namespace {

constexpr std::size_t kClipEntrySize = 48;

using section_bytes::append;

template <class T>
T read(const unsigned char* p) {
  return section_bytes::get<T>(p);
}

template <class T>
std::string raw(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string encode_clips(const std::vector<ClipRecord>& clips) {
  std::string table, strings;
  append<std::uint64_t>(table, clips.size());
  for (const ClipRecord& c : clips) {
    append<std::int64_t>(table, c.first_frame);
    append<std::int64_t>(table, c.frame_count);
    append<double>(table, c.fps);
    append<std::uint32_t>(table, static_cast<std::uint32_t>(strings.size()));
    append<std::uint32_t>(table, static_cast<std::uint32_t>(c.name.size()));
    strings += c.name;
    append<std::uint32_t>(table, static_cast<std::uint32_t>(strings.size()));
    append<std::uint32_t>(table, static_cast<std::uint32_t>(c.source.size()));
    strings += c.source;
    append<std::uint64_t>(table, 0);
  }
  return table + strings;
}

std::uint32_t u32(SectionType t) {
  return static_cast<std::uint32_t>(t);
}

}  // namespace

Status check_exemplar_count(std::int64_t exemplars) {
  if (exemplars <= kMaxIndexExemplars) return Ok{};
  return Error{"index: " + std::to_string(exemplars) + " exemplars, more than an index holds (" +
               std::to_string(kMaxIndexExemplars) +
               ": CenterView's edge counts are 16-bit); a larger --delta gives fewer exemplars"};
}

Result<std::vector<IndexSection>> encode_contents(const IndexContents& c) {
  const auto n = static_cast<std::int64_t>(c.poses.size() / kPoseFloats);
  const auto k = static_cast<std::int64_t>(c.exemplars.size());
  if (static_cast<std::int64_t>(c.frame_cluster.size()) != n)
    return Error{"index: frame_cluster size differs from the poses"};
  const auto top =
      c.levels.empty() ? k : static_cast<std::int64_t>(c.levels.back().exemplars.size());
  if (c.tree.leaf_count != top)
    return Error{"index: the tree's leaves differ from the top level's exemplars"};
  if (Status s = check_exemplar_count(c.levels.empty() ? k : top); !s) return s.error();
  if (!c.codes.empty() && static_cast<std::int64_t>(c.codes.size()) != n * kCodeDimension) {
    return Error{"index: codes size differs from the poses"};
  }
  std::string tree;
  append<std::uint32_t>(tree, static_cast<std::uint32_t>(c.tree.leaf_count));
  append<std::uint32_t>(tree, static_cast<std::uint32_t>(c.tree.node_count));
  append<std::uint32_t>(tree, static_cast<std::uint32_t>(c.tree.edges.size()));
  append<std::uint32_t>(tree, 0);
  for (const auto& [u, v] : c.tree.edges) {
    append<std::uint32_t>(tree, static_cast<std::uint32_t>(u));
    append<std::uint32_t>(tree, static_cast<std::uint32_t>(v));
  }
  std::vector<IndexSection> sections = {{u32(SectionType::kMetadata), c.metadata_json},
                                        {u32(SectionType::kClips), encode_clips(c.clips)},
                                        {u32(SectionType::kPoses), raw(c.poses)},
                                        {u32(SectionType::kFrameCluster), raw(c.frame_cluster)},
                                        {u32(SectionType::kExemplars), raw(c.exemplars)},
                                        {u32(SectionType::kTree), tree}};
  if (!c.levels.empty()) {
    std::string levels = encode_hierarchy(c.levels);
    // Never write levels this reader would refuse (the same checks as at load).
    if (Result<std::vector<HierarchyLevelView>> v = view_hierarchy(levels, c.exemplars.data(), k);
        !v)
      return Error{"index: hierarchy: " + v.error().message};
    sections.push_back({u32(SectionType::kHierarchy), std::move(levels)});
  }
  if (!c.codes.empty()) sections.push_back({u32(SectionType::kCodes), raw(c.codes)});
  if (!c.encoder.empty()) sections.push_back({u32(SectionType::kEncoder), c.encoder});
  if (!c.code_lists.list_start.empty()) {
    if (c.codes.empty() || c.code_lists.frames != n)
      return Error{"index: code lists without codes, or for other frames"};
    sections.push_back({u32(SectionType::kCodeLists), encode_code_lists(c.code_lists)});
  }
  if (!c.quantized_codes.codes.empty()) {
    if (c.quantized_codes.frames != n || c.quantized_codes.codes.size() != c.codes.size() ||
        c.quantized_codes.positions.size() != c.code_lists.list_start.size())
      return Error{"index: quantized codes without codes and lists, or for other frames"};
    sections.push_back(
        {u32(SectionType::kQuantizedCodes), encode_quantized_codes(c.quantized_codes)});
  }
  if (!c.clip_tags.empty()) {
    std::string tags = encode_clip_tags(c.clip_tags);
    // Never write tags this reader would refuse (the same checks as at load).
    if (Result<ClipTagsView> v = view_clip_tags(tags, static_cast<std::int64_t>(c.clips.size()));
        !v)
      return Error{"index: clip tags: " + v.error().message};
    sections.push_back({u32(SectionType::kClipTags), std::move(tags)});
  }
  if (!c.clip_mirrors.empty()) {
    std::string mirrors = encode_clip_mirrors(c.clip_mirrors);
    std::vector<std::int64_t> frames;
    for (const ClipRecord& clip : c.clips) frames.push_back(clip.frame_count);
    if (Result<ClipMirrorsView> v = view_clip_mirrors(mirrors, frames); !v)
      return Error{"index: clip mirrors: " + v.error().message};
    sections.push_back({u32(SectionType::kClipMirrors), std::move(mirrors)});
  }
  return sections;
}

std::int32_t IndexView::cluster_of(std::int64_t frame) const {
  return read<std::int32_t>(frame_cluster_ + 4 * frame);
}

std::int64_t IndexView::exemplar_frame(std::int32_t exemplar) const {
  return read<std::int64_t>(exemplars_ + 8 * static_cast<std::int64_t>(exemplar));
}

namespace {

// Version 1's K x K edge counts must be the tree's: then answers computed from the tree (as for
// version 2) equal what the matrix says.
Status check_stored_distances(std::string_view matrix, const UnrootedTree& tree) {
  const std::int64_t k = tree.leaf_count;
  if (static_cast<std::int64_t>(matrix.size()) != 2 * k * k) return Error{"size is not K x K"};
  const TreePreorder preorder = tree_preorder(tree, 0);
  std::vector<std::int32_t> counts(static_cast<std::size_t>(tree.node_count));
  std::vector<std::int32_t> path(counts.size());
  const auto* p = reinterpret_cast<const unsigned char*>(matrix.data());
  for (std::int32_t a = 0; a < k; ++a) {
    edge_counts_from(preorder, a, counts.data(), path.data());
    for (std::int32_t b = 0; b < k; ++b) {
      if (read<std::uint16_t>(p + 2 * (a * k + b)) != counts[preorder.position[b]])
        return Error{"row " + std::to_string(a) + " differs from the tree's edge counts"};
    }
  }
  return Ok{};
}

}  // namespace

Result<IndexView> IndexView::from(const MappedIndex& index) {
  const auto fail = [](SectionType t, const std::string& what) {
    return Error{
        "corrupt section " + std::string(section_name(static_cast<std::uint32_t>(t))) + ": " + what,
        kIndexCorrupt};
  };
  for (SectionType t : {SectionType::kMetadata, SectionType::kClips, SectionType::kPoses,
                        SectionType::kFrameCluster, SectionType::kExemplars, SectionType::kTree}) {
    if (!index.has(t)) return fail(t, "missing");
  }
  if (index.version() == 1 && !index.has(SectionType::kTreeDistances))
    return fail(SectionType::kTreeDistances, "missing (format version 1)");
  IndexView v;
  v.metadata_ = index.section(SectionType::kMetadata);
  const std::string_view poses = index.section(SectionType::kPoses);
  if (poses.size() % (kPoseFloats * sizeof(float)) != 0)
    return fail(SectionType::kPoses, "size is not N x 16 x 3 floats");
  v.frames_ = static_cast<std::int64_t>(poses.size() / (kPoseFloats * sizeof(float)));
  v.poses_ = reinterpret_cast<const float*>(poses.data());
  for (std::int64_t i = 0; i < v.frames_ * kPoseFloats; ++i) {
    if (!std::isfinite(v.poses_[i])) return fail(SectionType::kPoses, "NaN or infinite value");
  }

  const std::string_view clips = index.section(SectionType::kClips);
  const auto* cp = reinterpret_cast<const unsigned char*>(clips.data());
  if (clips.size() < 8) return fail(SectionType::kClips, "too short");
  const auto count = read<std::uint64_t>(cp);
  if (count == 0 || count > (clips.size() - 8) / kClipEntrySize)
    return fail(SectionType::kClips, "bad clip count");
  const std::size_t strings_at = 8 + count * kClipEntrySize;
  const std::size_t strings_size = clips.size() - strings_at;
  std::int64_t next = 0;
  for (std::uint64_t i = 0; i < count; ++i) {
    const unsigned char* e = cp + 8 + i * kClipEntrySize;
    ClipView c;
    c.first_frame = read<std::int64_t>(e);
    c.frame_count = read<std::int64_t>(e + 8);
    c.fps = read<double>(e + 16);
    const auto name_at = read<std::uint32_t>(e + 24), name_len = read<std::uint32_t>(e + 28);
    const auto src_at = read<std::uint32_t>(e + 32), src_len = read<std::uint32_t>(e + 36);
    if (static_cast<std::uint64_t>(name_at) + name_len > strings_size ||
        static_cast<std::uint64_t>(src_at) + src_len > strings_size) {
      return fail(SectionType::kClips, "clip " + std::to_string(i) + " names bytes past the end");
    }
    if (c.first_frame != next || c.frame_count <= 0 || c.frame_count > v.frames_ - next) {
      return fail(SectionType::kClips,
                  "clip " + std::to_string(i) + " does not continue the frames");
    }
    if (!(c.fps > 0 && c.fps < 1e4))
      return fail(SectionType::kClips, "clip " + std::to_string(i) + " has a bad fps");
    c.name = clips.substr(strings_at + name_at, name_len);
    c.source = clips.substr(strings_at + src_at, src_len);
    next += c.frame_count;
    v.clips_.push_back(c);
  }
  if (next != v.frames_)
    return fail(SectionType::kClips, "clips cover " + std::to_string(next) + " of the frames");

  const std::string_view ex = index.section(SectionType::kExemplars);
  if (ex.size() % 8 != 0 || ex.size() < 16) return fail(SectionType::kExemplars, "size");
  v.exemplar_count_ = static_cast<std::int64_t>(ex.size() / 8);
  // One tree over them all holds at most kMaxIndexExemplars; levels above lift that bound.
  if (Status s = check_exemplar_count(v.exemplar_count_); !s && !index.has(SectionType::kHierarchy))
    return fail(SectionType::kExemplars, s.error().message);
  v.exemplars_ = reinterpret_cast<const unsigned char*>(ex.data());
  for (std::int64_t k = 0; k < v.exemplar_count_; ++k) {
    const std::int64_t f = read<std::int64_t>(v.exemplars_ + 8 * k);
    if (f < 0 || f >= v.frames_ || (k > 0 && f <= read<std::int64_t>(v.exemplars_ + 8 * (k - 1)))) {
      return fail(SectionType::kExemplars, "entry " + std::to_string(k) + " is not a sorted frame");
    }
  }
  const std::string_view fc = index.section(SectionType::kFrameCluster);
  if (static_cast<std::int64_t>(fc.size()) != 4 * v.frames_)
    return fail(SectionType::kFrameCluster, "size");
  v.frame_cluster_ = reinterpret_cast<const unsigned char*>(fc.data());
  for (std::int64_t f = 0; f < v.frames_; ++f) {
    const std::int32_t c = v.cluster_of(f);
    if (c < 0 || c >= v.exemplar_count_)
      return fail(SectionType::kFrameCluster, "frame " + std::to_string(f));
  }
  for (std::int32_t k = 0; k < v.exemplar_count_; ++k) {
    if (v.cluster_of(v.exemplar_frame(k)) != k)
      return fail(SectionType::kFrameCluster, "an exemplar outside its own cluster");
  }

  std::int64_t top = v.exemplar_count_;
  if (index.has(SectionType::kHierarchy)) {
    if (index.version() < 3) return fail(SectionType::kHierarchy, "present before version 3");
    Result<std::vector<HierarchyLevelView>> levels = view_hierarchy(
        index.section(SectionType::kHierarchy), v.exemplar_frames(), v.exemplar_count_);
    if (!levels) return fail(SectionType::kHierarchy, levels.error().message);
    v.levels_ = std::move(levels.value());
    top = v.levels_.back().count;
    if (Status s = check_exemplar_count(top); !s)
      return fail(SectionType::kHierarchy, "top level: " + s.error().message);
  }
  const std::string_view tree = index.section(SectionType::kTree);
  const auto* tp = reinterpret_cast<const unsigned char*>(tree.data());
  if (tree.size() < 16) return fail(SectionType::kTree, "too short");
  v.tree_.leaf_count = static_cast<int>(read<std::uint32_t>(tp));
  v.tree_.node_count = static_cast<int>(read<std::uint32_t>(tp + 4));
  const auto edges = read<std::uint32_t>(tp + 8);
  if (v.tree_.leaf_count != top || v.tree_.node_count < 0 ||
      v.tree_.node_count > 2 * v.tree_.leaf_count || edges != (tree.size() - 16) / 8 ||
      (tree.size() - 16) % 8) {
    return fail(SectionType::kTree, "counts disagree with the top level's exemplars or the size");
  }
  for (std::uint32_t e = 0; e < edges; ++e) {
    v.tree_.edges.push_back({static_cast<int>(read<std::uint32_t>(tp + 16 + 8 * e)),
                             static_cast<int>(read<std::uint32_t>(tp + 20 + 8 * e))});
  }
  if (Status s = validate_tree(v.tree_); !s) return fail(SectionType::kTree, s.error().message);
  if (index.has(SectionType::kTreeDistances)) {
    const Status s = check_stored_distances(index.section(SectionType::kTreeDistances), v.tree_);
    if (!s) return fail(SectionType::kTreeDistances, s.error().message);
  }
  if (index.has(SectionType::kCodes)) {
    const std::string_view codes = index.section(SectionType::kCodes);
    if (static_cast<std::int64_t>(codes.size()) != v.frames_ * kCodeDimension * 4)
      return fail(SectionType::kCodes, "size is not N x 128 floats");
    v.codes_ = reinterpret_cast<const float*>(codes.data());
    for (std::int64_t i = 0; i < v.frames_ * kCodeDimension; ++i) {
      if (!std::isfinite(v.codes_[i])) return fail(SectionType::kCodes, "NaN or infinite value");
    }
  }
  v.encoder_ = index.section(SectionType::kEncoder);
  if (index.has(SectionType::kCodeLists)) {
    if (v.codes_ == nullptr) return fail(SectionType::kCodeLists, "present without codes");
    Result<CodeListsView> lists =
        view_code_lists(index.section(SectionType::kCodeLists), v.frames_);
    if (!lists) return fail(SectionType::kCodeLists, lists.error().message);
    v.code_lists_ = lists.value();
    v.has_code_lists_ = true;
  }
  if (index.has(SectionType::kQuantizedCodes)) {
    if (!v.has_code_lists_)
      return fail(SectionType::kQuantizedCodes, "present without codes and their lists");
    Result<QuantizedCodesView> q = view_quantized_codes(index.section(SectionType::kQuantizedCodes),
                                                        v.frames_, v.codes_, v.code_lists_);
    if (!q) return fail(SectionType::kQuantizedCodes, q.error().message);
    v.quantized_codes_ = q.value();
    v.has_quantized_codes_ = true;
  }
  if (index.has(SectionType::kClipTags)) {
    Result<ClipTagsView> tags = view_clip_tags(index.section(SectionType::kClipTags),
                                               static_cast<std::int64_t>(v.clips_.size()));
    if (!tags) return fail(SectionType::kClipTags, tags.error().message);
    v.clip_tags_ = std::move(tags.value());
    v.has_clip_tags_ = true;
  }
  if (index.has(SectionType::kClipMirrors)) {
    std::vector<std::int64_t> frames;
    for (const ClipView& clip : v.clips_) frames.push_back(clip.frame_count);
    Result<ClipMirrorsView> mirrors =
        view_clip_mirrors(index.section(SectionType::kClipMirrors), frames);
    if (!mirrors) return fail(SectionType::kClipMirrors, mirrors.error().message);
    v.clip_mirrors_ = mirrors.value();
    v.has_clip_mirrors_ = true;
  }
  return v;
}

}  // namespace posetree
