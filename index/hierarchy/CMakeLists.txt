# Exemplars to a hierarchy of exemplars: AP again on each level until the top fits a browsable
# tree, and a quartet tree over every group. Offline only: the daemon must not link it.
add_library(posetree_hierarchy
  src/exemplar_hierarchy.cpp
  src/hierarchy_files.cpp
)
target_include_directories(posetree_hierarchy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_hierarchy PUBLIC posetree_core posetree_abstraction posetree_tree
                      PRIVATE Threads::Threads)
posetree_warnings(posetree_hierarchy)
