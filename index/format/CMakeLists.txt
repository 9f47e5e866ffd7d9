# The .ptree index file: sections, checksums, mapping, and its typed contents.
add_library(posetree_format
  src/clip_mirrors.cpp
  src/clip_tags.cpp
  src/code_lists.cpp
  src/hierarchy_section.cpp
  src/index_contents.cpp
  src/index_file.cpp
  src/quantized_codes.cpp
)
target_include_directories(posetree_format PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_format PUBLIC posetree_core)
posetree_warnings(posetree_format)
