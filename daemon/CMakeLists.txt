# posetreed: the query logic (a library, tested without sockets), the server and the executable.

add_library(posetree_service
  src/code_scan.cpp
  src/frame_filter.cpp
  src/knn_lists.cpp
  src/knn_query.cpp
  src/knn_refine.cpp
  src/knn_selection.cpp
  src/node_spans.cpp
  src/query_handler.cpp
  src/recluster_query.cpp
  src/region_query.cpp
  src/request_stats.cpp
  src/served_index.cpp
  src/served_tree.cpp
  src/window_encoding.cpp
  src/workspace.cpp
)
target_include_directories(posetree_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# What serving needs and nothing more: the index reader (format), the encoder's inference, dense AP
# for Recluster (abstraction) and core (16-joint frame normalization and resampling for raw
# windows, the tree layout). Never import, tree (quartets, wQMC), training or eval: see
# posetree_check_links() at the end of the top-level CMakeLists.txt.
target_link_libraries(posetree_service PUBLIC posetree_format posetree_encoder posetree_protocol
                      PRIVATE posetree_abstraction posetree_core nlohmann_json::nlohmann_json)
posetree_warnings(posetree_service)

add_executable(posetreed src/posetreed_main.cpp src/server.cpp src/worker_pool.cpp src/peer_table.cpp
               src/message_frames.cpp src/index_lease.cpp src/reply_budget.cpp src/zap_handler.cpp
               src/connection_monitor.cpp src/front_end_security.cpp)
# posetree_client for its key files (posetree keygen writes them).
target_link_libraries(posetreed PRIVATE posetree_service posetree_client cppzmq spdlog::spdlog
                      CLI11::CLI11)
posetree_warnings(posetreed)

# The client library that applications link: the protocol and ZeroMQ, nothing of posetree's own.
add_library(posetree_client client/src/client.cpp client/src/curve_keys.cpp
            client/src/live_stream.cpp)
target_include_directories(posetree_client PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/client/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(posetree_client PUBLIC posetree_protocol PRIVATE cppzmq)
set_target_properties(posetree_client PROPERTIES EXPORT_NAME client)
posetree_warnings(posetree_client)
install(FILES client/include/posetree/client/client.h client/include/posetree/client/curve_keys.h
              client/include/posetree/client/live_stream.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/posetree/client)
