# Measures and baselines: KMeans, Splitting, Davies-Bouldin, cluster agreement (abstraction);
# neighbour joining, hierarchical KMeans, neighbourhood measures (tree); the encoder's evaluation;
# cross-format agreement of two readings of one take.
add_library(posetree_eval
  src/cluster_agreement.cpp
  src/davies_bouldin.cpp
  src/encoder_eval.cpp
  src/encoder_eval_inputs.cpp
  src/format_agreement.cpp
  src/hierarchical_kmeans.cpp
  src/kmeans.cpp
  src/neighbor_joining.cpp
  src/neighborhood_eval.cpp
  src/splitting.cpp
)
target_include_directories(posetree_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_eval PUBLIC posetree_core posetree_encoder
                      PRIVATE posetree_import posetree_abstraction)
posetree_warnings(posetree_eval)
