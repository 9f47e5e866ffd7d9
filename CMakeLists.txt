cmake_minimum_required(VERSION 3.20)
project(posetree VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(POSETREE_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(POSETREE_FUZZ "Build the libFuzzer targets, with every library instrumented (needs clang)" OFF)
option(POSETREE_BUILD_TESTS "Build the Catch2 test suite" ON)
option(POSETREE_BUILD_BENCHMARKS "Build the benchmark executables" OFF)
# The encoder's kernels also built for AVX2 + FMA, picked by CPUID at run time (x86-64, ELF).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(posetree_avx2_default ON)
else()
  set(posetree_avx2_default OFF)
endif()
option(POSETREE_ENCODER_AVX2 "Also build the encoder's kernels for AVX2 + FMA"
       ${posetree_avx2_default})
option(POSETREE_ENCODER_AVX512 "Also build the encoder's kernels for AVX-512"
       ${posetree_avx2_default})
option(POSETREE_MPI "posetree-build over MPI ranks (mpirun); off or MPI absent: one process only" ON)
set(POSETREE_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Folder with the larger shared CMU data; tests over it are skipped when absent")

# The C API's shared library (capi/) links the static stage libraries, so they must be PIC.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(PosetreeWarnings)
include(PosetreeSanitizers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(cppzmq REQUIRED)
find_package(spdlog REQUIRED)
# FBX, glTF and COLLADA import (posetree_import only; the daemon never links it).
find_package(assimp 5 REQUIRED)
# The builder across ranks (posetree_distributed, posetree-build only), where MPI is installed.
if(POSETREE_MPI)
  find_package(MPI COMPONENTS CXX)
endif()
if(POSETREE_MPI AND MPI_CXX_FOUND)
  message(STATUS "posetree: posetree-build runs over MPI ranks (MPI ${MPI_CXX_VERSION})")
  set(POSETREE_WITH_MPI ON)
else()
  message(STATUS "posetree: no MPI (or POSETREE_MPI=OFF): posetree-build runs as one process")
  set(POSETREE_WITH_MPI OFF)
endif()

add_subdirectory(index)
add_subdirectory(protocol)
add_subdirectory(daemon)
add_subdirectory(capi)
add_subdirectory(python)
add_subdirectory(tools)
add_subdirectory(web)
include(PosetreeInstall)

# The daemon serves an index; it must never link the offline stages it does not run.
include(PosetreeLinkCheck)
set(POSETREE_DAEMON_FORBIDDEN posetree_import posetree_tree posetree_hierarchy
    posetree_encoder_train posetree_eval posetree_build posetree_web_gateway assimp::assimp)
if(POSETREE_WITH_MPI)
  list(APPEND POSETREE_DAEMON_FORBIDDEN posetree_distributed MPI::MPI_CXX)
endif()
posetree_check_links(posetreed FORBIDDEN ${POSETREE_DAEMON_FORBIDDEN})
posetree_check_links(posetree_service FORBIDDEN ${POSETREE_DAEMON_FORBIDDEN})
posetree_check_links(posetree_capi FORBIDDEN ${POSETREE_DAEMON_FORBIDDEN})
# The broker only moves messages: no index reading, no encoder, no query code.
posetree_check_links(posetree-broker FORBIDDEN ${POSETREE_DAEMON_FORBIDDEN} posetree_service
                     posetree_format posetree_encoder posetree_abstraction)
if(POSETREE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# The README's first command: the main job on the bundled sample in data/.
add_custom_target(sample
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/sample
  COMMAND $<TARGET_FILE:posetree-build> index ${CMAKE_CURRENT_SOURCE_DIR}/data
          --out ${CMAKE_BINARY_DIR}/sample/sample.ptree --preset quick
  COMMAND $<TARGET_FILE:posetree-build> inspect ${CMAKE_BINARY_DIR}/sample/sample.ptree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli/sample_queries.sh $<TARGET_FILE:posetreed>
          $<TARGET_FILE:posetree> ${CMAKE_BINARY_DIR}/sample/sample.ptree
          ${CMAKE_CURRENT_SOURCE_DIR}/data
  DEPENDS posetree-build posetreed posetree
  USES_TERMINAL
  COMMENT "Building the index of the bundled sample (data/) into build/sample/, then querying it")

# The viewer on the sample's index (built first when missing): `cmake --build build --target viewer`.
add_custom_target(viewer
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/sample
  COMMAND test -f ${CMAKE_BINARY_DIR}/sample/sample.ptree || $<TARGET_FILE:posetree-build> index
          ${CMAKE_CURRENT_SOURCE_DIR}/data --out ${CMAKE_BINARY_DIR}/sample/sample.ptree --preset quick
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/open_viewer.sh $<TARGET_FILE:posetreed>
          $<TARGET_FILE:posetree-web> ${POSETREE_VIEWER_DIST} ${CMAKE_BINARY_DIR}/sample/sample.ptree
  DEPENDS posetree-build posetreed posetree-web
  USES_TERMINAL
  COMMENT "The viewer on build/sample/sample.ptree at http://127.0.0.1:8730/")
if(POSETREE_VIEWER_BUILT)
  add_dependencies(viewer posetree_viewer)
endif()
