#include "posetree/encoder/isa.h"

#include <cstdlib>
#include <cstring>
#include <initializer_list>

namespace posetree::encoder {
namespace {

Isa pick_isa() {
  const Isa fastest = isa_available(Isa::kAvx2) ? Isa::kAvx2 : Isa::kBaseline;
  const char* asked = std::getenv("POSETREE_ISA");
  if (asked == nullptr) return fastest;
  for (Isa isa : {Isa::kBaseline, Isa::kAvx2}) {
    if (std::strcmp(asked, isa_name(isa)) == 0 && isa_available(isa)) return isa;
  }
  return fastest;
}

}  // namespace

bool isa_available(Isa isa) {
  switch (isa) {
    case Isa::kBaseline:
      return true;
    case Isa::kAvx2:
#if defined(POSETREE_ENCODER_HAVE_AVX2)
      // libgcc's CPUID check includes the OS's XSAVE support for the YMM registers.
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
      return false;
#endif
  }
  return false;
}

const char* isa_name(Isa isa) {
  return isa == Isa::kAvx2 ? "avx2" : "baseline";
}

Isa selected_isa() {
  static const Isa isa = pick_isa();
  return isa;
}

}  // namespace posetree::encoder
