// The codes' 8-bit copy (section quantized_codes) that KNN scans before re-scoring exactly.
#pragma once

#include <cstdint>

#include "posetree/format/code_lists.h"
#include "posetree/format/quantized_codes.h"

namespace posetree {

// Each of the 128 dimensions spread over 0..255 between its least and greatest value, rounded
// to the nearest level, the codes laid out in the order of `lists`' runs; the bound is the
// largest distance of any frame's copy from its code.
QuantizedCodes quantize_codes(const float* codes, std::int64_t frames, const CodeLists& lists);

}  // namespace posetree
