find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(posetree_test_main STATIC support/test_main.cpp support/test_support.cpp)
target_include_directories(posetree_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(posetree_test_main PUBLIC Catch2::Catch2 posetree_core)
target_compile_definitions(posetree_test_main PUBLIC
  POSETREE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  POSETREE_SHARED_DATA="${POSETREE_SHARED_DATA}")
posetree_warnings(posetree_test_main)

# One Catch2 executable per stage, its cases under the stage's ctest prefix ("import/...").
# Tiny fixtures and the bundled sample in data/ only.
function(posetree_stage_tests stage)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LINKS")
  add_executable(posetree_${stage}_tests ${ARG_SOURCES})
  target_link_libraries(posetree_${stage}_tests PRIVATE posetree_test_main ${ARG_LINKS})
  posetree_warnings(posetree_${stage}_tests)
  # A test name that matches no test case (a ';' in it splits the CMake list) fails, not passes.
  catch_discover_tests(posetree_${stage}_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "${stage}/")
endfunction()

posetree_stage_tests(core SOURCES core/atomic_file_test.cpp core/npy_test.cpp core/text_input_test.cpp
  core/tree_preorder_test.cpp
  LINKS posetree_core)
posetree_stage_tests(import
  SOURCES import/asf_amc_reader_test.cpp import/bad_input_test.cpp import/bvh_reader_test.cpp
          import/joint_map_test.cpp import/motion_importer_test.cpp import/pose_normalizer_test.cpp
          import/rest_retarget_test.cpp import/scene_reader_test.cpp
  LINKS posetree_import)
# ap_implicit_pass_test.cpp, pose_similarity_test.cpp and sklearn_noise_test.cpp check the
# stage's private headers, through its INTERFACE target.
posetree_stage_tests(abstraction
  SOURCES abstraction/affinity_propagation_test.cpp abstraction/ap_float_pass_test.cpp
          abstraction/ap_implicit_pass_test.cpp abstraction/ap_invariants_test.cpp
          abstraction/pose_similarity_test.cpp abstraction/sklearn_noise_test.cpp
          abstraction/sparse_ap_test.cpp abstraction/sharded_sparse_ap_test.cpp
  LINKS posetree_abstraction_internals posetree_import posetree_eval)
posetree_stage_tests(tree SOURCES tree/tree_stage_test.cpp tree/tree_progress_test.cpp
  LINKS posetree_tree posetree_eval)
# Levels of exemplars on two bundled takes, with a small cap that forces two or three levels.
posetree_stage_tests(hierarchy SOURCES hierarchy/exemplar_hierarchy_test.cpp
  LINKS posetree_hierarchy posetree_import)
posetree_stage_tests(encoder
  SOURCES encoder/encoder_codes_test.cpp encoder/encoder_dtw_test.cpp
          encoder/encoder_gradient_test.cpp encoder/encoder_isa_test.cpp
          encoder/encoder_model_file_test.cpp encoder/encoder_training_test.cpp
          encoder/encoder_rig_augmentation_test.cpp
  LINKS posetree_encoder_train)
# The default kernels follow POSETREE_ISA; and the AVX2 objects keep their Eigen code to
# themselves (the build checks it too, cmake/check_isa_object.sh).
add_test(NAME encoder/isa_env_baseline COMMAND posetree_encoder_tests "[isa]")
set_tests_properties(encoder/isa_env_baseline PROPERTIES ENVIRONMENT POSETREE_ISA=baseline)
get_property(isa_objects GLOBAL PROPERTY POSETREE_ISA_OBJECTS)
foreach(entry IN LISTS isa_objects)
  string(REPLACE "|" ";" parts "${entry}")
  list(POP_FRONT parts object)
  get_filename_component(object_name ${object} NAME_WE)
  add_test(NAME encoder/isa_symbols_${object_name}
           COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/check_isa_object.sh ${CMAKE_NM} ${CMAKE_READELF}
                   ${object} ${parts})
endforeach()
posetree_stage_tests(format
  SOURCES format/index_contents_test.cpp format/index_file_test.cpp format/index_golden_test.cpp
          format/hierarchy_section_test.cpp
  LINKS posetree_format posetree_import posetree_abstraction posetree_tree)
posetree_stage_tests(build SOURCES build/build_index_test.cpp build/clip_tags_test.cpp
  build/clip_mirrors_test.cpp
  LINKS posetree_build)
posetree_stage_tests(eval SOURCES eval/abstraction_baselines_test.cpp eval/encoder_eval_test.cpp
  LINKS posetree_eval posetree_abstraction)

# Tests over ../shared/data: each exits with 77 (ctest: skipped) when the folder is absent.
add_executable(posetree_shared_tests shared/shared_data_test.cpp shared/shared_encoder_eval_test.cpp
  shared/shared_retarget_test.cpp)
target_link_libraries(posetree_shared_tests PRIVATE posetree_test_main posetree_import
  posetree_encoder_train posetree_eval)
posetree_warnings(posetree_shared_tests)
catch_discover_tests(posetree_shared_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "shared/" PROPERTIES SKIP_RETURN_CODE 77)

# The command line: exit codes, --json, and that a failed run leaves earlier outputs whole.
add_test(NAME cli/import COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_import_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})
# The builder over MPI ranks (mpirun on localhost), where MPI was found at configure time.
if(POSETREE_WITH_MPI)
  add_test(NAME cli/mpi-builder COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_mpi_test.sh
           $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
endif()
add_test(NAME cli/abstract COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_abstract_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})

# libFuzzer over the readers of untrusted bytes (clang only): cmake -DCMAKE_CXX_COMPILER=clang++
# -DPOSETREE_FUZZ=ON, which instruments every library (cmake/PosetreeSanitizers.cmake).
if(POSETREE_FUZZ)
  function(posetree_fuzz_target exe library)
    add_executable(${exe} ${exe}.cpp)
    target_compile_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${exe} PRIVATE ${library})
    posetree_warnings(${exe})
  endfunction()
  posetree_fuzz_target(fuzz_motion_readers posetree_import)
  posetree_fuzz_target(fuzz_index_reader posetree_format)
  posetree_fuzz_target(fuzz_daemon_requests posetree_service)
  target_compile_definitions(fuzz_daemon_requests PRIVATE POSETREE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# A short fuzzing run of every reader of untrusted bytes, in a clang build of its own.
find_program(POSETREE_CLANGXX clang++)
if(POSETREE_CLANGXX AND NOT POSETREE_FUZZ)
  add_test(NAME fuzz/readers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_readers.sh
           ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/fuzz ${POSETREE_CLANGXX})
endif()
add_test(NAME cli/tree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_tree_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})

# posetree-build train and encode: outputs, resume, refusals.
add_test(NAME cli/encoder COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_encoder_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})
# posetree-eval encoder on the bundled sample: the report, saved models, refusals.
add_test(NAME cli/eval-encoder COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_eval_encoder_test.sh
         $<TARGET_FILE:posetree-eval> ${PROJECT_SOURCE_DIR})
add_test(NAME cli/index COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_index_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})
# posetree-build index killed at every stage, on a full disk, over a changed cache entry.
add_test(NAME cli/build-faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_build_faults_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})

# posetreed end to end over a tiny index that the fixture test builds first (about 10 s), with
# KNN's lists although it is small (they then probe every list), so the tests cover that path.
set(POSETREE_DAEMON_TEST_INDEX ${CMAKE_CURRENT_BINARY_DIR}/daemon-test/tiny.ptree)
add_test(NAME daemon/tiny-index
         COMMAND $<TARGET_FILE:posetree-build> index
                 ${PROJECT_SOURCE_DIR}/data/cmu/bvh-daz/07_01.bvh
                 ${PROJECT_SOURCE_DIR}/data/cmu/bvh-daz/09_01.bvh
                 ${PROJECT_SOURCE_DIR}/data/cmu/asf-amc/01/01_02.amc
                 --preset quick --epochs 5 --knn-lists-min-frames 1
                 --out ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(daemon/tiny-index PROPERTIES FIXTURES_SETUP daemon_index)
# The same library with levels above its exemplars (at most 12 top leaves); part of the same
# fixture, so every test that needs the tiny index has it too (catch_discover_tests passes one
# fixture name only).
set(POSETREE_LEVELS_TEST_INDEX ${CMAKE_CURRENT_BINARY_DIR}/daemon-test/levels.ptree)
add_test(NAME daemon/levels-index
         COMMAND $<TARGET_FILE:posetree-build> index
                 ${PROJECT_SOURCE_DIR}/data/cmu/bvh-daz/07_01.bvh
                 ${PROJECT_SOURCE_DIR}/data/cmu/bvh-daz/09_01.bvh
                 ${PROJECT_SOURCE_DIR}/data/cmu/asf-amc/01/01_02.amc
                 --preset quick --epochs 5 --knn-lists-min-frames 1 --max-leaves 12
                 --out ${POSETREE_LEVELS_TEST_INDEX})
set_tests_properties(daemon/levels-index PROPERTIES FIXTURES_SETUP daemon_index)
add_executable(posetree_daemon_tests daemon_integration_test.cpp daemon_robustness_test.cpp daemon_process.cpp
               daemon_review_handler_test.cpp daemon_review_server_test.cpp
               daemon_network_test.cpp daemon_disconnect_test.cpp daemon_broker_test.cpp daemon_broker_failover_test.cpp broker_test_support.cpp daemon_replica_set_test.cpp
               daemon_live_stream_test.cpp live_stream_order_test.cpp)
target_link_libraries(posetree_daemon_tests PRIVATE posetree_test_main posetree_client posetree_service
                      posetree_broker
                      posetree_encoder posetree_abstraction posetree_import cppzmq)
target_compile_definitions(posetree_daemon_tests PRIVATE
  POSETREED_PATH="$<TARGET_FILE:posetreed>"
  POSETREE_BROKER_PATH="$<TARGET_FILE:posetree-broker>"
  POSETREE_DAEMON_TEST_INDEX="${POSETREE_DAEMON_TEST_INDEX}"
  POSETREE_LEVELS_TEST_INDEX="${POSETREE_LEVELS_TEST_INDEX}")
add_dependencies(posetree_daemon_tests posetreed posetree-broker)
posetree_warnings(posetree_daemon_tests)
catch_discover_tests(posetree_daemon_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "daemon/"
                     PROPERTIES FIXTURES_REQUIRED daemon_index)
# posetree_service in process, no daemon: request costs and the KNN handler against brute force.
add_executable(posetree_service_tests service/request_handling_test.cpp
               service/knn_lists_test.cpp service/hierarchy_requests_test.cpp
               service/knn_filter_test.cpp service/filter_scopes_test.cpp
               service/filter_fixtures.cpp service/served_contents.cpp)
target_link_libraries(posetree_service_tests PRIVATE posetree_test_main posetree_client
                      posetree_service posetree_build)
target_compile_definitions(posetree_service_tests PRIVATE
  POSETREE_DAEMON_TEST_INDEX="${POSETREE_DAEMON_TEST_INDEX}"
  POSETREE_LEVELS_TEST_INDEX="${POSETREE_LEVELS_TEST_INDEX}")
posetree_warnings(posetree_service_tests)
catch_discover_tests(posetree_service_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "service/"
                     PROPERTIES FIXTURES_REQUIRED daemon_index)
# No heap allocation per request on the hot paths once warm (counts global operator new).
add_executable(posetree_daemon_allocation_test daemon_allocation_test.cpp)
target_link_libraries(posetree_daemon_allocation_test PRIVATE posetree_service)
posetree_warnings(posetree_daemon_allocation_test)
# GCC cannot see that the replaced operator new pairs with the replaced delete.
target_compile_options(posetree_daemon_allocation_test PRIVATE -Wno-mismatched-new-delete)
target_link_options(posetree_daemon_allocation_test PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc
                    -Wl,--wrap=realloc -Wl,--wrap=posix_memalign)
add_test(NAME daemon/no-allocation-per-request
         COMMAND posetree_daemon_allocation_test ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(daemon/no-allocation-per-request PROPERTIES FIXTURES_REQUIRED daemon_index)
# And on every level of a hierarchical index (group trees' Tree, CenterView, Region, KNN scope).
add_test(NAME daemon/no-allocation-per-request-on-levels
         COMMAND posetree_daemon_allocation_test ${POSETREE_LEVELS_TEST_INDEX})
set_tests_properties(daemon/no-allocation-per-request-on-levels PROPERTIES
                     FIXTURES_REQUIRED daemon_index)
# The client library installed and used from a separate CMake project (find_package(posetree)).
add_test(NAME install/client-package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/client_package_test.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(install/client-package PROPERTIES FIXTURES_REQUIRED daemon_index)
# posetree-build hierarchy: its files, --json, the top tree as `tree` makes it, refusals.
add_test(NAME cli/hierarchy COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_hierarchy_test.sh
         $<TARGET_FILE:posetree-build> ${PROJECT_SOURCE_DIR})
# --clip-tags and --mirror through the builder, the daemon's filters from the CLI, and a replayed
# stream (builds a two-take index, a few seconds).
add_test(NAME cli/filters COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_filters_test.sh
         $<TARGET_FILE:posetree-build> $<TARGET_FILE:posetreed> $<TARGET_FILE:posetree>
         ${PROJECT_SOURCE_DIR})
# posetree's global options before or after the command, and its --help examples.
add_test(NAME cli/query-options COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_query_test.sh
         $<TARGET_FILE:posetreed> $<TARGET_FILE:posetree> ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(cli/query-options PROPERTIES FIXTURES_REQUIRED daemon_index)
# posetree-broker and posetreed --replica-of from the command line: refusals and a replica set.
add_test(NAME cli/broker COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_broker_test.sh
         $<TARGET_FILE:posetreed> $<TARGET_FILE:posetree-broker> $<TARGET_FILE:posetree>
         ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(cli/broker PROPERTIES FIXTURES_REQUIRED daemon_index)

# The C API: tests/capi/.
add_subdirectory(capi)

# The Python client against posetreed on the tiny index (pytest; Debian's python3-zmq,
# python3-flatbuffers, python3-numpy, python3-pytest): its answers against the CLI's --json.
execute_process(COMMAND ${POSETREE_PYTHON} -c "import zmq, flatbuffers, numpy, pytest"
                RESULT_VARIABLE python_modules_missing OUTPUT_QUIET ERROR_QUIET)
if(POSETREE_PYTHON AND NOT python_modules_missing)
  add_test(NAME python/client
           COMMAND ${POSETREE_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python/client PROPERTIES FIXTURES_REQUIRED daemon_index
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=${CMAKE_BINARY_DIR}/python;POSETREED=$<TARGET_FILE:posetreed>;POSETREE_CLI=$<TARGET_FILE:posetree>;POSETREE_BUILD_CLI=$<TARGET_FILE:posetree-build>;POSETREE_TEST_INDEX=${POSETREE_DAEMON_TEST_INDEX};POSETREE_LEVELS_INDEX=${POSETREE_LEVELS_TEST_INDEX};POSETREE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
else()
  message(STATUS "python/client test left out: ${POSETREE_PYTHON} lacks zmq, flatbuffers, numpy or pytest (.ci/install-deps.sh)")
endif()

# posetree-web: its checks before forwarding (no sockets), then the viewer in headless Chromium
# against posetreed on the tiny index and the levels index (tests/web/; skipped, exit 77, without
# node, Chromium or the built viewer). Screenshots land in build/web-test-artifacts/.
add_executable(posetree_web_tests web/gateway_test.cpp)
target_link_libraries(posetree_web_tests PRIVATE posetree_test_main posetree_web_gateway)
posetree_warnings(posetree_web_tests)
catch_discover_tests(posetree_web_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "web/")
add_test(NAME web/viewer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/viewer_test.sh)
set_tests_properties(web/viewer PROPERTIES FIXTURES_REQUIRED daemon_index SKIP_RETURN_CODE 77
  TIMEOUT 300
  ENVIRONMENT "POSETREED=$<TARGET_FILE:posetreed>;POSETREE_CLI=$<TARGET_FILE:posetree>;POSETREE_WEB=$<TARGET_FILE:posetree-web>;POSETREE_VIEWER_DIR=${CMAKE_BINARY_DIR}/web/viewer;POSETREE_TEST_INDEX=${POSETREE_DAEMON_TEST_INDEX};POSETREE_LEVELS_INDEX=${POSETREE_LEVELS_TEST_INDEX};POSETREE_ARTIFACTS=${CMAKE_BINARY_DIR}/web-test-artifacts;POSETREE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
