// The .ptree container: little-endian, versioned header, section table, 64-byte aligned sections.
#pragma once

#include <cstdint>
#include <string_view>

namespace posetree {

// "PTREEIDX" at offset 0.
constexpr char kIndexMagic[8] = {'P', 'T', 'R', 'E', 'E', 'I', 'D', 'X'};
// Bumped on any incompatible change; readers refuse newer versions and keep reading older ones.
// 1: with the K x K leaf edge-count section. 2: without it (edge counts come from the tree).
// 3: version 2 plus levels above the exemplars (section hierarchy), the tree section then being
// the top level's; written only for such indexes, so a one-level index stays version 2.
constexpr std::uint32_t kIndexFormatVersion = 3;
constexpr std::uint32_t kIndexOneLevelFormatVersion = 2;
constexpr std::uint32_t kIndexOldestFormatVersion = 1;
constexpr std::size_t kIndexHeaderSize = 64;
constexpr std::size_t kIndexSectionEntrySize = 32;
constexpr std::size_t kIndexAlignment = 64;
constexpr std::uint32_t kIndexMaxSections = 64;

// Header, all little-endian:
//   0 magic[8] · 8 u32 version · 12 u32 flags · 16 u64 file size · 24 u32 section count ·
//   28 u32 CRC-32 of the section table · 32 u32 CRC-32 of the header (this field as 0) · 36 zeros
// Section table entry (from offset 64, one per section):
//   0 u32 type · 4 u32 flags · 8 u64 offset · 16 u64 size · 24 u32 CRC-32 of the bytes · 28 zeros

// Section types; values never change, new types get new values.
enum class SectionType : std::uint32_t {
  kMetadata = 1,         // JSON: build parameters, tool version, build id, skeleton, fps
  kClips = 2,            // the clip table
  kPoses = 3,            // N x 16 x 3 float32
  kFrameCluster = 4,     // N x int32: each frame's exemplar (index into kExemplars)
  kExemplars = 5,        // K x int64 frame indices
  kTree = 6,             // the unrooted tree over the exemplars
  kTreeDistances = 7,    // K x K uint16 leaf edge counts: version 1 only (required there)
  kCodes = 8,            // N x 128 float32
  kEncoder = 9,          // encoder weights
  kCodeLists = 16,       // the KNN inverted file over the codes (code_lists.h); optional
  kHierarchy = 17,       // levels above the exemplars (hierarchy_section.h); version 3 only
  kQuantizedCodes = 18,  // the codes' 8-bit copy KNN scans first (quantized_codes.h); optional
  kClipTags = 19,        // each clip's tags, which filters name (clip_tags.h); optional
  kClipMirrors = 20,     // which clips are mirrors of which (clip_mirrors.h); optional
};

// The most exemplars an index holds: leaf-to-leaf edge counts, at most K - 1, are uint16 in the
// protocol's CenterView.
constexpr std::int64_t kMaxIndexExemplars = 65536;

// The name of a section type for messages ("poses"), or "unknown".
std::string_view section_name(std::uint32_t type);

// Error codes of MappedIndex::open, distinct so callers can act on them.
enum IndexErrorCode : int {
  kIndexNotAnIndex = 1,
  kIndexNewerFormat = 2,
  kIndexTruncated = 3,
  kIndexCorrupt = 4,
  kIndexIo = 5,
};

}  // namespace posetree
