# posetreed: the query logic (a library, tested without sockets), the server and the executable.

# The request counters and latency histograms (Stats), which the broker's front end shares.
add_library(posetree_request_stats STATIC src/request_stats.cpp)
target_include_directories(posetree_request_stats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_request_stats PUBLIC posetree_protocol)
posetree_warnings(posetree_request_stats)

add_library(posetree_service
  src/browse_queries.cpp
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
  src/served_index.cpp
  src/served_tree.cpp
  src/skeleton_window.cpp
  src/stats_query.cpp
  src/window_encoding.cpp
  src/workspace.cpp
)
target_include_directories(posetree_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# What serving needs and nothing more: the index reader (format), the encoder's inference, dense AP
# for Recluster (abstraction), core (16-joint frame normalization and resampling for raw
# windows, the tree layout) and the joint maps (a raw skeleton's joints to the 16). Never import
# (its readers, assimp), tree (quartets, wQMC), training or eval: see posetree_check_links() at
# the end of the top-level CMakeLists.txt.
target_link_libraries(posetree_service PUBLIC posetree_format posetree_encoder posetree_protocol
                      posetree_request_stats
                      PRIVATE posetree_abstraction posetree_core posetree_joint_maps
                      nlohmann_json::nlohmann_json)
posetree_warnings(posetree_service)

# What a ZeroMQ front end needs, posetreed's and posetree-broker's alike: message frames, the ZAP
# handler and connection count, CURVE key rules, and the replicas' control messages.
add_library(posetree_front_end STATIC src/message_frames.cpp src/zap_handler.cpp
            src/connection_monitor.cpp src/front_end_security.cpp src/replica_protocol.cpp)
target_include_directories(posetree_front_end PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# posetree_client for its key files (posetree keygen writes them); core for Result.
target_link_libraries(posetree_front_end PUBLIC posetree_request_stats posetree_client posetree_core
                      cppzmq spdlog::spdlog)
posetree_warnings(posetree_front_end)

add_executable(posetreed src/posetreed_main.cpp src/server.cpp src/front_end.cpp src/index_reloader.cpp src/worker_pool.cpp src/peer_table.cpp src/peer_socket.cpp
               src/index_lease.cpp src/reply_budget.cpp src/replica_link.cpp)
target_link_libraries(posetreed PRIVATE posetree_service posetree_front_end posetree_client cppzmq
                      spdlog::spdlog CLI11::CLI11)
posetree_warnings(posetreed)

# posetree-broker: the replicas' load balancer; no index code at all (just the front end's).
add_library(posetree_broker STATIC broker/broker.cpp broker/broker_routing.cpp broker/replica_set.cpp broker/request_table.cpp)
target_include_directories(posetree_broker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/broker)
target_link_libraries(posetree_broker PUBLIC posetree_front_end posetree_protocol)
posetree_warnings(posetree_broker)
add_executable(posetree-broker broker/broker_main.cpp)
target_link_libraries(posetree-broker PRIVATE posetree_broker CLI11::CLI11)
posetree_warnings(posetree-broker)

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
