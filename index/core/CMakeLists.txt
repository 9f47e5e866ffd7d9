# What every stage shares: Result, atomic files, CRC-32, .npy, the 16-joint skeleton, pose sets,
# per-frame normalization, the standard skeleton posed by bone rotations, resampling, the unrooted
# tree with Newick, its layout and preorder adjacency, process time and memory.
add_library(posetree_core
  src/atomic_file.cpp
  src/crc32.cpp
  src/frame_normalizer.cpp
  src/npy.cpp
  src/pose_set.cpp
  src/posed_skeleton.cpp
  src/process_stats.cpp
  src/resampler.cpp
  src/skeleton16.cpp
  src/text_input.cpp
  src/tree_layout.cpp
  src/tree_preorder.cpp
  src/unrooted_tree.cpp
  src/unrooted_tree_newick.cpp
)
target_include_directories(posetree_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE ZLIB::ZLIB)
posetree_warnings(posetree_core)
