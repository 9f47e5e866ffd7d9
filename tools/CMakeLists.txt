# The programs, a folder each, every one a thin shell over library calls; all land in build/tools/.
# build/: posetree-build (one file per command); eval/: posetree-eval; cli/: posetree, over the
# daemon's client library (one file per command family); bench/: benchmarks and posetree-bench;
# common/: what more than one program's command line shares.
add_executable(posetree-build
  build/posetree_build.cpp
  build/builder_ranks.cpp
  build/shards_summary.cpp
  build/abstract_command.cpp
  build/encode_command.cpp
  build/hierarchy_command.cpp
  build/import_command.cpp
  build/index_command.cpp
  build/inspect_command.cpp
  build/render_tree_command.cpp
  build/train_command.cpp
  build/tree_command.cpp
)
target_link_libraries(posetree-build PRIVATE posetree_build posetree_abstraction posetree_tree
                      posetree_hierarchy
                      posetree_format posetree_eval CLI11::CLI11 nlohmann_json::nlohmann_json)
target_link_libraries(posetree-build PRIVATE posetree_encoder_train)
if(POSETREE_WITH_MPI)
  target_link_libraries(posetree-build PRIVATE posetree_distributed)
  target_compile_definitions(posetree-build PRIVATE POSETREE_WITH_MPI=1)
endif()
target_include_directories(posetree-build PRIVATE common)
posetree_warnings(posetree-build)

if(POSETREE_BUILD_BENCHMARKS)
  add_executable(bench-import bench/bench_import.cpp)
  target_link_libraries(bench-import PRIVATE posetree_import)
  posetree_warnings(bench-import)
  add_executable(bench-tree bench/bench_tree.cpp)
  target_link_libraries(bench-tree PRIVATE posetree_tree)
  posetree_warnings(bench-tree)
  add_executable(bench-encoder bench/bench_encoder.cpp bench/fma_peak.cpp)
  target_link_libraries(bench-encoder PRIVATE posetree_encoder_train)
  posetree_warnings(bench-encoder)
  # posetree-build index per stage on the sample and the shared data; time to map and check.
  add_executable(bench-index bench/bench_index.cpp)
  target_link_libraries(bench-index PRIVATE posetree_format nlohmann_json::nlohmann_json)
  posetree_warnings(bench-index)
  # The daemon's handlers without sockets: where a request's time goes, transport aside.
  add_executable(bench-handlers bench/bench_handlers.cpp)
  target_link_libraries(bench-handlers PRIVATE posetree_service CLI11::CLI11)
  posetree_warnings(bench-handlers)
  # A large index: load time, handlers on every level, KNN over loopback (bench_scale.sh).
  add_executable(bench-scale bench/bench_scale.cpp)
  target_link_libraries(bench-scale PRIVATE posetree_service posetree_client CLI11::CLI11
                        Threads::Threads)
  posetree_warnings(bench-scale)
  # The C API in process (libposetree.so) beside the handler alone, per request type.
  add_executable(bench-capi bench/bench_capi.cpp)
  target_link_libraries(bench-capi PRIVATE posetree_capi posetree_service CLI11::CLI11)
  posetree_warnings(bench-capi)
  # A bare ZeroMQ echo: the round-trip floor under posetreed's latency on this machine.
  add_executable(bench-transport bench/bench_transport.cpp)
  target_link_libraries(bench-transport PRIVATE cppzmq CLI11::CLI11 Threads::Threads)
  posetree_warnings(bench-transport)
  # Hostile peers (never reading, Recluster floods) beside one well-behaved KNN client.
  add_executable(bench-flood bench/bench_flood.cpp)
  target_link_libraries(bench-flood PRIVATE posetree_client cppzmq CLI11::CLI11 Threads::Threads)
  posetree_warnings(bench-flood)
  # Dense and sparse AP beside scikit-learn (bench_ap_sklearn.py) on the same poses.
  add_executable(bench-ap bench/bench_ap.cpp)
  target_link_libraries(bench-ap PRIVATE posetree_abstraction posetree_eval CLI11::CLI11
                      nlohmann_json::nlohmann_json)
  target_compile_definitions(bench-ap PRIVATE POSETREE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  posetree_warnings(bench-ap)
  # Dense AP's noise stage alone: sequential LegacyNormal against the pipelined draws.
  add_executable(bench-noise bench/bench_noise.cpp)
  target_link_libraries(bench-noise PRIVATE posetree_abstraction_internals)
  posetree_warnings(bench-noise)
  # KNN beside FAISS and hnswlib on the same codes (Debian's libfaiss-dev, libhnswlib-dev; the
  # benchmark is left out without them); bench-knn-index makes its large indexes.
  add_executable(bench-knn-index bench/bench_knn_index.cpp)
  target_link_libraries(bench-knn-index PRIVATE posetree_build CLI11::CLI11)
  posetree_warnings(bench-knn-index)
  find_package(faiss QUIET)
  find_package(OpenMP QUIET)
  find_path(HNSWLIB_INCLUDE_DIR hnswlib/hnswlib.h)
  if(faiss_FOUND AND OpenMP_CXX_FOUND AND HNSWLIB_INCLUDE_DIR)
    add_executable(bench-knn bench/bench_knn.cpp)
    target_include_directories(bench-knn SYSTEM PRIVATE ${HNSWLIB_INCLUDE_DIR})
    target_link_libraries(bench-knn PRIVATE posetree_service faiss OpenMP::OpenMP_CXX
                          CLI11::CLI11 Threads::Threads)
    posetree_warnings(bench-knn)
  else()
    message(STATUS "bench-knn left out: it needs libfaiss-dev and libhnswlib-dev")
  endif()
endif()

add_executable(posetree-eval eval/posetree_eval.cpp eval/eval_abstraction_command.cpp
  eval/eval_tree_command.cpp eval/eval_encoder_command.cpp eval/encoder_eval_report.cpp
  eval/eval_agreement_command.cpp)
target_link_libraries(posetree-eval PRIVATE posetree_import posetree_abstraction posetree_tree
                      posetree_eval posetree_encoder_train CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(posetree-eval PRIVATE common)
posetree_warnings(posetree-eval)

# posetree: the command line over the daemon's client library.
add_executable(posetree cli/posetree_cli.cpp cli/cli_common.cpp cli/browse_commands.cpp
  cli/search_commands.cpp cli/frame_commands.cpp cli/keygen_command.cpp cli/stream_command.cpp)
target_link_libraries(posetree PRIVATE posetree_client posetree_import CLI11::CLI11
                      nlohmann_json::nlohmann_json)
posetree_warnings(posetree)

# posetree-bench: a load generator against a running posetreed (not a test).
add_executable(posetree-bench bench/posetree_bench.cpp)
target_link_libraries(posetree-bench PRIVATE posetree_client CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads)
posetree_warnings(posetree-bench)
