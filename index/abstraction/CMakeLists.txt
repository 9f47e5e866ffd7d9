# Poses to exemplars: the similarity, dense and sparse Affinity Propagation, scikit-learn's noise,
# the nearest-neighbour graph (vantage-point tree) that sparse AP runs on.
add_library(posetree_abstraction
  src/affinity_propagation.cpp
  src/ap_float_pass.cpp
  src/ap_implicit_pass.cpp
  src/ap_kernels.cpp
  src/mt19937_block.cpp
  src/numpy_random.cpp
  src/pose_similarity.cpp
  src/pose_similarity_median.cpp
  src/pose_vp_tree.cpp
  src/row_shards.cpp
  src/similarity_graph.cpp
  src/similarity_rows.cpp
  src/sklearn_noise.cpp
  src/sparse_affinity_propagation.cpp
  src/sparse_ap_checkpoint.cpp
  src/sparse_ap_labels.cpp
  src/sparse_ap_plan.cpp
)
target_include_directories(posetree_abstraction PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_abstraction PUBLIC posetree_core)
posetree_warnings(posetree_abstraction)
# AP must round exactly as numpy does, so no fused multiply-adds even under -march=native.
set_source_files_properties(src/ap_kernels.cpp src/ap_implicit_pass.cpp
                            src/affinity_propagation.cpp src/pose_similarity.cpp
                            src/pose_vp_tree.cpp src/similarity_rows.cpp
                            src/numpy_random.cpp src/sklearn_noise.cpp
                            src/sparse_affinity_propagation.cpp src/sparse_ap_labels.cpp
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# The private headers (AP passes, noise, similarity rows), for the tests and benchmarks that
# check them directly; nothing else includes src/.
add_library(posetree_abstraction_internals INTERFACE)
target_include_directories(posetree_abstraction_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(posetree_abstraction_internals INTERFACE posetree_abstraction)
