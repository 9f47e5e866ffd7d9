# Exemplars to an unrooted tree: pose features, weighted quartets, weighted Quartet Max-Cut, and
# their progress reports.
add_library(posetree_tree
  src/pose_features.cpp
  src/quartet_maxcut.cpp
  src/quartets.cpp
  src/tree_progress.cpp
)
target_include_directories(posetree_tree PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_tree PUBLIC posetree_core)
posetree_warnings(posetree_tree)
