# The offline library: readers, normalization and (later) the index stages. Depends on Eigen only.
add_library(posetree_index
  src/affinity_propagation.cpp
  src/amc_reader.cpp
  src/ap_float_pass.cpp
  src/ap_implicit_pass.cpp
  src/ap_kernels.cpp
  src/asf_reader.cpp
  src/atomic_file.cpp
  src/bvh_reader.cpp
  src/cluster_agreement.cpp
  src/davies_bouldin.cpp
  src/crc32.cpp
  src/hierarchical_kmeans.cpp
  src/index_contents.cpp
  src/index_file.cpp
  src/joint_detect.cpp
  src/joint_map.cpp
  src/kmeans.cpp
  src/mt19937_block.cpp
  src/motion_importer.cpp
  src/neighbor_joining.cpp
  src/neighborhood_eval.cpp
  src/newick_reader.cpp
  src/npy.cpp
  src/numpy_random.cpp
  src/off_diagonal_median.cpp
  src/pose_features.cpp
  src/pose_normalizer.cpp
  src/pose_set.cpp
  src/quartet_maxcut.cpp
  src/quartets.cpp
  src/pose_similarity.cpp
  src/pose_vp_tree.cpp
  src/raw_clip.cpp
  src/resampler.cpp
  src/rotation.cpp
  src/similarity_graph.cpp
  src/similarity_rows.cpp
  src/skeleton16.cpp
  src/sklearn_noise.cpp
  src/sparse_affinity_propagation.cpp
  src/splitting.cpp
  src/text_input.cpp
  src/tree_layout.cpp
  src/unrooted_tree.cpp
)
target_include_directories(posetree_index PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_index PUBLIC Eigen3::Eigen)
posetree_warnings(posetree_index)
# AP must round exactly as numpy does, so no fused multiply-adds even under -march=native.
set_source_files_properties(src/ap_kernels.cpp src/ap_implicit_pass.cpp
                            src/affinity_propagation.cpp src/pose_similarity.cpp
                            src/pose_vp_tree.cpp src/similarity_rows.cpp
                            src/numpy_random.cpp src/sklearn_noise.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
