# The pose-context encoder: inference (what the daemon links) and training, as two libraries.
add_library(posetree_encoder
  runtime/src/codes.cpp
  runtime/src/dtw.cpp
  runtime/src/forward.cpp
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
  training/src/trainer.cpp
)
target_include_directories(posetree_encoder_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/training/include)
target_link_libraries(posetree_encoder_train PUBLIC posetree_encoder)
posetree_warnings(posetree_encoder_train)
