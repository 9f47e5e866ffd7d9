// Writing and memory-mapping the .ptree container (format in index_format.h).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/format/index_format.h"

namespace posetree {

// One section to write.
struct IndexSection {
  std::uint32_t type = 0;
  std::string bytes;
};

// The whole file's bytes: header, table, sections aligned to 64 bytes, checksums filled in.
// `version` goes into the header as given (an older one only for tests of old files); 0: the
// oldest that holds these sections (3 with a hierarchy section, else 2).
Result<std::string> encode_index(const std::vector<IndexSection>& sections,
                                 std::uint32_t version = 0);

// encode_index, written atomically (temporary file, fsync, rename): an interrupted or failed
// write never leaves a partial index at `path` and never destroys the previous one.
Status write_index_file(const std::string& path, const std::vector<IndexSection>& sections);

// A section as the reader found it.
struct SectionEntry {
  std::uint32_t type = 0;
  std::uint32_t flags = 0;
  std::uint64_t offset = 0;
  std::uint64_t size = 0;
  std::uint32_t crc = 0;
};

// A read-only view of an index; every offset and size is checked against the file before use.
class MappedIndex {
 public:
  // Maps `path` read-only (a stray write faults instead of corrupting). The cheap check covers
  // magic, version, sizes, header and table checksums; `deep` also checks every section's CRC.
  static Result<MappedIndex> open(const std::string& path, bool deep);
  // The same checks over bytes in memory (tests, fuzzing); the bytes must outlive the view.
  static Result<MappedIndex> view(const void* data, std::size_t size, const std::string& name,
                                  bool deep);

  MappedIndex(MappedIndex&& other) noexcept;
  MappedIndex& operator=(MappedIndex&& other) noexcept;
  MappedIndex(const MappedIndex&) = delete;
  MappedIndex& operator=(const MappedIndex&) = delete;
  ~MappedIndex();

  std::uint32_t version() const { return version_; }
  std::uint64_t file_size() const { return size_; }
  const std::vector<SectionEntry>& sections() const { return sections_; }
  // The bytes of the section of this type, or an empty view when absent.
  std::string_view section(SectionType type) const;
  bool has(SectionType type) const;
  // Checks every section's CRC (what `deep` does at open).
  Status verify_checksums() const;

 private:
  MappedIndex() = default;
  Status check(bool deep);

  std::string name_;
  const unsigned char* data_ = nullptr;
  std::uint64_t size_ = 0;
  void* mapping_ = nullptr;  // set when this object owns an mmap
  std::uint32_t version_ = 0;
  std::vector<SectionEntry> sections_;
};

}  // namespace posetree
