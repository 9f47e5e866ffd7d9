# The pose-context encoder: inference (what the daemon links) and training, as two libraries.
# Their kernel layer (the forward and backward passes over Eigen) is compiled once per
# instruction set: in the libraries themselves for baseline x86-64, and with -mavx2 -mfma into
# one sealed object each (cmake/PosetreeIsaLibrary.cmake); isa.cpp picks one by CPUID at run time.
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
  training/src/segment_gradient.cpp
  training/src/step_gradient.cpp
  training/src/train_kernels.cpp
  training/src/trainer.cpp
)
target_include_directories(posetree_encoder_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/training/include)
target_link_libraries(posetree_encoder_train PUBLIC posetree_encoder)
posetree_warnings(posetree_encoder_train)

if(POSETREE_ENCODER_AVX2)
  include(PosetreeIsaLibrary)
  set(includes ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include ${CMAKE_CURRENT_SOURCE_DIR}/training/include)
  posetree_isa_library(posetree_encoder_avx2 ISA avx2 FLAGS -mavx2 -mfma
    ENTRIES posetree_encoder_kernels_avx2_encode SOURCES ${encoder_runtime_kernels}
    INCLUDES ${includes} LINKS posetree_core Eigen3::Eigen)
  posetree_isa_library(posetree_encoder_train_avx2 ISA avx2 FLAGS -mavx2 -mfma
    ENTRIES posetree_encoder_kernels_avx2_train SOURCES ${encoder_train_kernels}
    INCLUDES ${includes} LINKS posetree_core Eigen3::Eigen)
  target_link_libraries(posetree_encoder PRIVATE posetree_encoder_avx2)
  target_link_libraries(posetree_encoder_train PRIVATE posetree_encoder_train_avx2)
  target_compile_definitions(posetree_encoder PRIVATE POSETREE_ENCODER_HAVE_AVX2)
  target_compile_definitions(posetree_encoder_train PRIVATE POSETREE_ENCODER_HAVE_AVX2)
endif()
