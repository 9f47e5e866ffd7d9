# libposetree.so: the in-process C API (include/posetree.h) over the daemon's handler library, so
# that an engine answers queries without a daemon, with the daemon's code.
enable_language(C)

add_library(posetree_capi SHARED src/index_handle.cpp src/browse_calls.cpp src/search_calls.cpp)
target_include_directories(posetree_capi PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(posetree_capi PRIVATE posetree_service)
# Only posetree_* crosses the library's edge: hidden C++ internals, a versioned symbol map, and
# the static stages' symbols kept local, so an engine's own copies of Eigen or FlatBuffers never
# meet ours.
set_target_properties(posetree_capi PROPERTIES
  OUTPUT_NAME posetree
  VERSION 1.0.0  # the C ABI's own version: SOVERSION 1 until an incompatible change
  SOVERSION 1
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  EXPORT_NAME c
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/posetree.map)
target_link_options(posetree_capi PRIVATE
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/posetree.map -Wl,--exclude-libs,ALL
  -Wl,--no-undefined)
posetree_warnings(posetree_capi)

# The example an engine programmer reads first; a test runs it on the tiny index.
add_executable(posetree_c_example examples/knn_example.c)
target_link_libraries(posetree_c_example PRIVATE posetree_capi)
set_target_properties(posetree_c_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                    C_EXTENSIONS OFF)
target_compile_options(posetree_c_example PRIVATE -Wall -Wextra -Wpedantic -Werror)

# `cmake --install`: the library, its header, a CMake package (find_package(posetree_c) gives
# posetree::c) and a pkg-config file (pkg-config --cflags --libs posetree).
include(CMakePackageConfigHelpers)
install(TARGETS posetree_capi EXPORT posetree_cTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES include/posetree.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT posetree_cTargets NAMESPACE posetree::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree_c)
configure_package_config_file(cmake/posetree_cConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/posetree_cConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree_c)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/posetree_cConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/posetree_cConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/posetree_cConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree_c)
# Relocatable: the prefix is found from the .pc file's own folder, so `--prefix P` works too.
file(RELATIVE_PATH POSETREE_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig
     ${CMAKE_INSTALL_PREFIX})
configure_file(cmake/posetree.pc.in ${CMAKE_CURRENT_BINARY_DIR}/posetree.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/posetree.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
