// The encoder's weights as bytes: little-endian, magic "PTENCODR", a version, checked sizes and an
// FNV-1a checksum, so that a truncated or foreign file is refused with a clear error.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "posetree/core/result.h"
#include "posetree/encoder/model.h"

namespace posetree::encoder {

inline constexpr std::uint32_t kModelFormatVersion = 1;

// The bytes of `model` (the index file embeds the same bytes as a section).
std::string serialize_model(const EncoderModel<float>& model);

// Parses bytes from serialize_model; `source` names the file in errors.
Result<EncoderModel<float>> deserialize_model(std::string_view bytes, const std::string& source);

// File versions; writing is atomic.
Status write_model(const std::string& path, const EncoderModel<float>& model);
Result<EncoderModel<float>> read_model(const std::string& path);

}  // namespace posetree::encoder
