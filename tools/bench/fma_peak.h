// The FMA throughput one core reaches here, measured (a VM hides its clock): the yardstick for
// the encoder's GFLOP/s.
#pragma once

// Floating-point operations per second (an FMA counts two) of independent float FMAs with
// 256-bit (AVX2) or 512-bit (AVX-512) vectors over about `seconds`; 0 where the CPU lacks them.
double fma_peak_avx2(double seconds);
double fma_peak_avx512(double seconds);
