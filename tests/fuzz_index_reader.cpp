// libFuzzer target: MappedIndex must refuse or accept any bytes without crashing. Odd first
// bytes feed the bytes as they are; even ones edit a valid index (3 bytes per edit: offset, xor),
// which reaches the checks past the checksums.
#include <cstddef>
#include <cstdint>
#include <string>

#include "posetree/core/crc32.h"
#include "posetree/format/index_file.h"

namespace {

const std::string& valid_index() {
  static const std::string bytes = [] {
    std::vector<posetree::IndexSection> sections = {
        {static_cast<std::uint32_t>(posetree::SectionType::kMetadata), "{\"n\": 3}"},
        {static_cast<std::uint32_t>(posetree::SectionType::kPoses), std::string(576, '\x11')},
        {static_cast<std::uint32_t>(posetree::SectionType::kExemplars), std::string(24, '\x02')}};
    return posetree::encode_index(sections).value();
  }();
  return bytes;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  if (data[0] & 1) {
    auto index = posetree::MappedIndex::view(data + 1, size - 1, "fuzz.ptree", true);
    if (index.ok()) (void)index.value().section(posetree::SectionType::kPoses);
    return 0;
  }
  std::string bytes = valid_index();
  for (std::size_t i = 1; i + 2 < size; i += 3) {
    const std::size_t at = (static_cast<std::size_t>(data[i]) << 8 | data[i + 1]) % bytes.size();
    bytes[at] = static_cast<char>(bytes[at] ^ data[i + 2]);
  }
  // Half the time, reseal the checksums so that the checks behind them are exercised too.
  if (data[0] & 2) {
    const std::uint32_t count = static_cast<std::uint8_t>(bytes[24]) % 8;
    if (64 + 32 * count <= bytes.size()) {
      const std::uint32_t table = posetree::crc32(bytes.data() + 64, 32 * count);
      for (int k = 0; k < 4; ++k) bytes[28 + k] = static_cast<char>(table >> (8 * k));
    }
    for (int k = 0; k < 4; ++k) bytes[32 + k] = 0;
    const std::uint32_t header = posetree::crc32(bytes.data(), 64);
    for (int k = 0; k < 4; ++k) bytes[32 + k] = static_cast<char>(header >> (8 * k));
  }
  auto index = posetree::MappedIndex::view(bytes.data(), bytes.size(), "fuzz.ptree", data[0] & 4);
  if (index.ok()) {
    for (const auto& s : index.value().sections()) (void)s;
    (void)index.value().section(posetree::SectionType::kPoses);
  }
  return 0;
}
