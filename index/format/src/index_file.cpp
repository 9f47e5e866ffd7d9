#include "posetree/format/index_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>
#include <thread>
#include <vector>

#include "posetree/core/atomic_file.h"
#include "posetree/core/crc32.h"

namespace posetree {
namespace {

void put32(std::string& out, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
void put64(std::string& out, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}
std::uint32_t get32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}
std::uint64_t get64(const unsigned char* p) {
  return static_cast<std::uint64_t>(get32(p)) | static_cast<std::uint64_t>(get32(p + 4)) << 32;
}
std::uint64_t align_up(std::uint64_t v) {
  return (v + kIndexAlignment - 1) / kIndexAlignment * kIndexAlignment;
}

}  // namespace

std::string_view section_name(std::uint32_t type) {
  static constexpr std::string_view kNames[] = {
      "",          "metadata", "clips",          "poses", "frame_cluster",
      "exemplars", "tree",     "tree_distances", "codes", "encoder"};
  if (type == static_cast<std::uint32_t>(SectionType::kCodeLists)) return "code_lists";
  if (type == static_cast<std::uint32_t>(SectionType::kHierarchy)) return "hierarchy";
  if (type == static_cast<std::uint32_t>(SectionType::kQuantizedCodes)) return "quantized_codes";
  if (type == static_cast<std::uint32_t>(SectionType::kClipTags)) return "clip_tags";
  if (type == static_cast<std::uint32_t>(SectionType::kClipMirrors)) return "clip_mirrors";
  return type > 0 && type < std::size(kNames) ? kNames[type] : "unknown";
}

Result<std::string> encode_index(const std::vector<IndexSection>& sections, std::uint32_t version) {
  if (sections.size() > kIndexMaxSections) return Error{"index: too many sections"};
  if (version == 0) {
    const bool levels = std::any_of(sections.begin(), sections.end(), [](const IndexSection& s) {
      return s.type == static_cast<std::uint32_t>(SectionType::kHierarchy);
    });
    version = levels ? kIndexFormatVersion : kIndexOneLevelFormatVersion;
  }
  for (std::size_t i = 0; i < sections.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (sections[i].type == sections[j].type) {
        return Error{"index: section " + std::string(section_name(sections[i].type)) +
                     " given twice"};
      }
    }
  }
  const std::uint64_t table_end = kIndexHeaderSize + kIndexSectionEntrySize * sections.size();
  std::uint64_t offset = align_up(table_end);
  std::vector<std::uint64_t> offsets;
  for (const IndexSection& s : sections) {
    offsets.push_back(offset);
    offset = align_up(offset + s.bytes.size());
  }
  std::string out(offset, '\0');
  std::memcpy(out.data(), kIndexMagic, sizeof kIndexMagic);
  put32(out, 8, version);
  put32(out, 12, 0);
  put64(out, 16, out.size());
  put32(out, 24, static_cast<std::uint32_t>(sections.size()));
  for (std::size_t i = 0; i < sections.size(); ++i) {
    const std::size_t e = kIndexHeaderSize + kIndexSectionEntrySize * i;
    put32(out, e, sections[i].type);
    put64(out, e + 8, offsets[i]);
    put64(out, e + 16, sections[i].bytes.size());
    put32(out, e + 24, crc32(sections[i].bytes.data(), sections[i].bytes.size()));
    std::memcpy(out.data() + offsets[i], sections[i].bytes.data(), sections[i].bytes.size());
  }
  put32(out, 28, crc32(out.data() + kIndexHeaderSize, table_end - kIndexHeaderSize));
  put32(out, 32, crc32(out.data(), kIndexHeaderSize));
  return out;
}

Status write_index_file(const std::string& path, const std::vector<IndexSection>& sections) {
  Result<std::string> bytes = encode_index(sections);
  if (!bytes) return Error{path + ": " + bytes.error().message};
  return write_file_atomically(path, bytes.value());
}

Status MappedIndex::check(bool deep) {
  const auto fail = [&](int code, const std::string& what) {
    return Error{name_ + ": " + what, code};
  };
  if (size_ < sizeof kIndexMagic || std::memcmp(data_, kIndexMagic, sizeof kIndexMagic) != 0) {
    const bool prefix =
        size_ > 0 && std::memcmp(data_, kIndexMagic, std::min<std::uint64_t>(size_, 8)) == 0;
    return prefix ? fail(kIndexTruncated,
                         "truncated: " + std::to_string(size_) + " bytes, no complete header")
                  : fail(kIndexNotAnIndex, "not a posetree index (no PTREEIDX magic)");
  }
  if (size_ < kIndexHeaderSize) {
    return fail(kIndexTruncated,
                "truncated: " + std::to_string(size_) + " bytes, no complete header");
  }
  version_ = get32(data_ + 8);
  if (version_ > kIndexFormatVersion) {
    return fail(kIndexNewerFormat, "index format version " + std::to_string(version_) +
                                       " is newer than this reader's (" +
                                       std::to_string(kIndexFormatVersion) + "); update posetree");
  }
  unsigned char header[kIndexHeaderSize];
  std::memcpy(header, data_, kIndexHeaderSize);
  std::memset(header + 32, 0, 4);
  if (version_ < kIndexOldestFormatVersion ||
      crc32(header, kIndexHeaderSize) != get32(data_ + 32)) {
    return fail(kIndexCorrupt, "corrupt header (checksum mismatch)");
  }
  const std::uint64_t declared = get64(data_ + 16);
  if (declared > size_) {
    return fail(kIndexTruncated, "truncated: the header declares " + std::to_string(declared) +
                                     " bytes, the file has " + std::to_string(size_));
  }
  if (declared < size_)
    return fail(kIndexCorrupt,
                "corrupt: " + std::to_string(size_ - declared) + " bytes after the declared end");
  const std::uint32_t count = get32(data_ + 24);
  if (count > kIndexMaxSections)
    return fail(kIndexCorrupt, "corrupt header: " + std::to_string(count) + " sections");
  const std::uint64_t table_end = kIndexHeaderSize + kIndexSectionEntrySize * count;
  if (table_end > size_)
    return fail(kIndexCorrupt, "corrupt header: the section table passes the end");
  if (crc32(data_ + kIndexHeaderSize, table_end - kIndexHeaderSize) != get32(data_ + 28)) {
    return fail(kIndexCorrupt, "corrupt section table (checksum mismatch)");
  }
  sections_.clear();
  for (std::uint32_t i = 0; i < count; ++i) {
    const unsigned char* e = data_ + kIndexHeaderSize + kIndexSectionEntrySize * i;
    SectionEntry s{get32(e), get32(e + 4), get64(e + 8), get64(e + 16), get32(e + 24)};
    const std::string what = "corrupt section " + std::string(section_name(s.type)) + ": ";
    if (s.offset % kIndexAlignment != 0 || s.offset < table_end)
      return fail(kIndexCorrupt, what + "bad offset");
    if (s.size > size_ || s.offset > size_ - s.size)
      return fail(kIndexCorrupt, what + "passes the end of the file");
    for (const SectionEntry& other : sections_) {
      if (other.type == s.type) return fail(kIndexCorrupt, what + "appears twice");
      if (s.offset < other.offset + other.size && other.offset < s.offset + s.size) {
        return fail(kIndexCorrupt,
                    what + "overlaps section " + std::string(section_name(other.type)));
      }
    }
    sections_.push_back(s);
  }
  return deep ? verify_checksums() : Status(Ok{});
}

Status MappedIndex::verify_checksums() const {
  // Sections are summed on up to four threads, largest first (a large index's deep check is
  // bound by them); failures are then reported in table order, whichever thread found them.
  std::vector<std::size_t> by_size(sections_.size());
  for (std::size_t i = 0; i < by_size.size(); ++i) by_size[i] = i;
  std::sort(by_size.begin(), by_size.end(),
            [&](std::size_t a, std::size_t b) { return sections_[a].size > sections_[b].size; });
  std::vector<std::uint32_t> sums(sections_.size(), 0);
  std::atomic<std::size_t> next{0};
  const auto sum_some = [&] {
    for (std::size_t i = next++; i < by_size.size(); i = next++) {
      const SectionEntry& s = sections_[by_size[i]];
      sums[by_size[i]] = crc32(data_ + s.offset, s.size);
    }
  };
  std::uint64_t bytes = 0;
  for (const SectionEntry& s : sections_) bytes += s.size;
  // Small files stay on one thread: starting threads would cost more than it saves.
  const unsigned helpers = bytes < (64u << 20)
                               ? 0u
                               : std::min({std::max(std::thread::hardware_concurrency(), 1u) - 1,
                                           3u, static_cast<unsigned>(sections_.size() / 2)});
  std::vector<std::thread> threads;
  try {
    for (unsigned t = 0; t < helpers; ++t) threads.emplace_back(sum_some);
  } catch (const std::system_error&) {
    // No thread to spare: the ones started, and this one, sum the rest.
  }
  sum_some();
  for (std::thread& t : threads) t.join();
  for (std::size_t i = 0; i < sections_.size(); ++i) {
    const SectionEntry& s = sections_[i];
    if (sums[i] != s.crc) {
      return Error{
          name_ + ": corrupt section " + std::string(section_name(s.type)) + " (checksum mismatch)",
          kIndexCorrupt};
    }
  }
  return Ok{};
}

Result<MappedIndex> MappedIndex::view(const void* data, std::size_t size, const std::string& name,
                                      bool deep) {
  MappedIndex index;
  index.name_ = name;
  index.data_ = static_cast<const unsigned char*>(data);
  index.size_ = size;
  Status s = index.check(deep);
  if (!s) return s.error();
  return index;
}

Result<MappedIndex> MappedIndex::open(const std::string& path, bool deep) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Error{path + ": cannot open: " + std::strerror(errno), kIndexIo};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return Error{path + ": not a regular file", kIndexIo};
  }
  MappedIndex index;
  index.name_ = path;
  index.size_ = static_cast<std::uint64_t>(st.st_size);
  if (index.size_ > 0) {
    void* m = ::mmap(nullptr, index.size_, PROT_READ, MAP_SHARED, fd, 0);
    if (m == MAP_FAILED) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      return Error{path + ": cannot map: " + why, kIndexIo};
    }
    index.mapping_ = m;
    index.data_ = static_cast<const unsigned char*>(m);
  }
  ::close(fd);
  static const unsigned char kEmpty = 0;
  if (!index.data_) index.data_ = &kEmpty;
  Status s = index.check(deep);
  if (!s) return s.error();
  return index;
}

MappedIndex::MappedIndex(MappedIndex&& o) noexcept {
  *this = std::move(o);
}

MappedIndex& MappedIndex::operator=(MappedIndex&& o) noexcept {
  if (this != &o) {
    if (mapping_) ::munmap(mapping_, size_);
    name_ = std::move(o.name_);
    data_ = o.data_;
    size_ = o.size_;
    mapping_ = o.mapping_;
    version_ = o.version_;
    sections_ = std::move(o.sections_);
    o.mapping_ = nullptr;
    o.data_ = nullptr;
    o.size_ = 0;
  }
  return *this;
}

MappedIndex::~MappedIndex() {
  if (mapping_) ::munmap(mapping_, size_);
}

std::string_view MappedIndex::section(SectionType type) const {
  for (const SectionEntry& s : sections_) {
    if (s.type == static_cast<std::uint32_t>(type)) {
      return {reinterpret_cast<const char*>(data_ + s.offset), static_cast<std::size_t>(s.size)};
    }
  }
  return {};
}

bool MappedIndex::has(SectionType type) const {
  return std::any_of(sections_.begin(), sections_.end(), [&](const SectionEntry& s) {
    return s.type == static_cast<std::uint32_t>(type);
  });
}

}  // namespace posetree
