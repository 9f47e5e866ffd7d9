# `cmake --install`: the programs, and the client library as a CMake package, so that an
# application finds it with find_package(posetree) and links posetree::client.
include(CMakePackageConfigHelpers)

install(TARGETS posetree-build posetree-eval posetreed posetree-broker posetree
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS posetree_client posetree_protocol EXPORT posetreeTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT posetreeTargets NAMESPACE posetree::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/posetreeConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/posetreeConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/posetreeConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/posetreeConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/posetreeConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/posetree)
