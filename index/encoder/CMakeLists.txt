# The pose-context encoder: inference (what the daemon links) and training, as two libraries.
# Their kernel layer (the forward and backward passes over Eigen) is compiled once per
# instruction set: in the libraries themselves for baseline x86-64, and for AVX2 + FMA and AVX-512
# into one sealed object each (cmake/PosetreeIsaLibrary.cmake); isa.cpp picks by CPUID at run time.
set(encoder_runtime_kernels runtime/src/forward.cpp runtime/src/encode_kernels.cpp)
set(encoder_train_kernels runtime/src/forward.cpp training/src/backward.cpp
    training/src/segment_gradient.cpp training/src/train_kernels.cpp)

add_library(posetree_encoder
  ${encoder_runtime_kernels}
  runtime/src/codes.cpp
  runtime/src/dtw.cpp
  runtime/src/isa.cpp
  runtime/src/kernels.cpp
  runtime/src/model.cpp
  runtime/src/model_file.cpp
  runtime/src/segments.cpp
)
target_include_directories(posetree_encoder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_link_libraries(posetree_encoder PUBLIC posetree_core Eigen3::Eigen Threads::Threads)
posetree_warnings(posetree_encoder)

add_library(posetree_encoder_train
  training/src/adam.cpp
  training/src/backward.cpp
  training/src/checkpoint.cpp
  training/src/rig_augmentation.cpp
  training/src/segment_gradient.cpp
  training/src/step_gradient.cpp
  training/src/train_kernels.cpp
  training/src/trainer.cpp
)
target_include_directories(posetree_encoder_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/training/include)
target_link_libraries(posetree_encoder_train PUBLIC posetree_encoder)
posetree_warnings(posetree_encoder_train)

# One sealed object per extra instruction set and library; the libraries learn which exist.
set(encoder_isa_flags_avx2 -mavx2 -mfma)
# GCC 12's AVX-512 intrinsics start from _mm512_undefined_*(), which -W(maybe-)uninitialized flag.
set(encoder_isa_flags_avx512 -mavx512f -mavx512dq -mavx512vl -mavx2 -mfma
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized>)
foreach(isa IN ITEMS avx2 avx512)
  string(TOUPPER ${isa} ISA)
  if(NOT POSETREE_ENCODER_${ISA})
    continue()
  endif()
  include(PosetreeIsaLibrary)
  set(includes ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include ${CMAKE_CURRENT_SOURCE_DIR}/training/include)
  posetree_isa_library(posetree_encoder_${isa} ISA ${isa} FLAGS ${encoder_isa_flags_${isa}}
    ENTRIES posetree_encoder_kernels_${isa}_encode SOURCES ${encoder_runtime_kernels}
    INCLUDES ${includes} LINKS posetree_core Eigen3::Eigen)
  posetree_isa_library(posetree_encoder_train_${isa} ISA ${isa} FLAGS ${encoder_isa_flags_${isa}}
    ENTRIES posetree_encoder_kernels_${isa}_train SOURCES ${encoder_train_kernels}
    INCLUDES ${includes} LINKS posetree_core Eigen3::Eigen)
  target_link_libraries(posetree_encoder PRIVATE posetree_encoder_${isa})
  target_link_libraries(posetree_encoder_train PRIVATE posetree_encoder_train_${isa})
  target_compile_definitions(posetree_encoder PRIVATE POSETREE_ENCODER_HAVE_${ISA})
  target_compile_definitions(posetree_encoder_train PRIVATE POSETREE_ENCODER_HAVE_${ISA})
endforeach()
