// Which instruction set the encoder's hot kernels use: picked once by CPUID, POSETREE_ISA
// overrides.
#pragma once

namespace posetree::encoder {

// The builds of the kernels (README, "Pose-context encoder"): baseline x86-64, AVX2 + FMA, and
// AVX-512 (F, DQ, VL, with FMA).
enum class Isa { kBaseline, kAvx2, kAvx512 };

// Every build, slowest first.
constexpr Isa kAllIsas[] = {Isa::kBaseline, Isa::kAvx2, Isa::kAvx512};

// Whether this binary has `isa`'s kernels and this CPU and OS can run them.
bool isa_available(Isa isa);

// "baseline", "avx2" or "avx512".
const char* isa_name(Isa isa);

// The default for every workspace: POSETREE_ISA=baseline|avx2|avx512 when set to an available one,
// else the fastest available. Read once per process.
Isa selected_isa();

}  // namespace posetree::encoder
