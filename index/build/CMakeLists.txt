# The whole offline job as a library call (build_index): every stage, the stage cache keys, the
# dense/sparse AP choice and the index's metadata. posetree-build's `index` is a shell over it.
add_library(posetree_build src/abstraction_stage.cpp src/build_index.cpp src/build_ranks.cpp
            src/tree_stage.cpp src/clip_tags_file.cpp src/code_lists_builder.cpp
            src/code_quantizer.cpp src/encoder_stage.cpp src/hierarchy_stage.cpp
            src/mirrored_clips.cpp src/stage_cache.cpp)
target_include_directories(posetree_build PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_build
  # abstraction is public: BuildOptions names its RankExchange, BuildReport its ApShards.
  PUBLIC posetree_import posetree_encoder_train posetree_format posetree_abstraction
  PRIVATE posetree_tree posetree_hierarchy nlohmann_json::nlohmann_json)
# The version in every index's metadata is the project's (CMakeLists.txt's project()).
target_compile_definitions(posetree_build PRIVATE POSETREE_VERSION="${PROJECT_VERSION}")
posetree_warnings(posetree_build)
