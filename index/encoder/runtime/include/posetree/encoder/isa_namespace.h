// The namespace of the encoder's kernel layer (forward, backward, their tapes): one per
// instruction-set build, so the Eigen code of one build can never stand in for another's.
#pragma once

// Set by CMake for the objects of another instruction set (index/encoder/CMakeLists.txt).
#ifndef POSETREE_ENCODER_ISA
#define POSETREE_ENCODER_ISA baseline
#endif

// This build's extern "C" entry point for a kernel table (`encode`, `train`), e.g.
// posetree_encoder_kernels_avx2_train: the only global symbols its objects may define.
#define POSETREE_ENCODER_ENTRY(kind) POSETREE_ENCODER_ENTRY_EXPAND(POSETREE_ENCODER_ISA, kind)
#define POSETREE_ENCODER_ENTRY_EXPAND(isa, kind) POSETREE_ENCODER_ENTRY_PASTE(isa, kind)
#define POSETREE_ENCODER_ENTRY_PASTE(isa, kind) posetree_encoder_kernels_##isa##_##kind
