#include "posetree/encoder/isa.h"

#include <cstdlib>
#include <cstring>
#include <initializer_list>

namespace posetree::encoder {
namespace {

Isa pick_isa() {
  Isa fastest = Isa::kBaseline;
  for (Isa isa : kAllIsas) {
    if (isa_available(isa)) fastest = isa;
  }
  const char* asked = std::getenv("POSETREE_ISA");
  if (asked == nullptr) return fastest;
  for (Isa isa : kAllIsas) {
    if (std::strcmp(asked, isa_name(isa)) == 0 && isa_available(isa)) return isa;
  }
  return fastest;
}

}  // namespace

bool isa_available(Isa isa) {
  // libgcc's CPUID checks include the OS's XSAVE support for the YMM and ZMM registers.
  switch (isa) {
    case Isa::kBaseline:
      return true;
    case Isa::kAvx2:
#if defined(POSETREE_ENCODER_HAVE_AVX2)
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
      return false;
#endif
    case Isa::kAvx512:
#if defined(POSETREE_ENCODER_HAVE_AVX512)
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("fma");
#else
      return false;
#endif
  }
  return false;
}

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::kBaseline:
      return "baseline";
    case Isa::kAvx2:
      return "avx2";
    case Isa::kAvx512:
      return "avx512";
  }
  return "baseline";
}

Isa selected_isa() {
  static const Isa isa = pick_isa();
  return isa;
}

}  // namespace posetree::encoder
