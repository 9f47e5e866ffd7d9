# posetree-web, the viewer's gateway: Boost.Beast (HTTP and WebSocket, header-only) in front of
# posetreed, through the client library. The daemon never links it (PosetreeLinkCheck).
find_package(Boost 1.70 REQUIRED)

add_library(posetree_web_gateway STATIC
  src/daemon_relay.cpp
  src/error_reply.cpp
  src/gateway_limits.cpp
  src/http_session.cpp
  src/request_check.cpp
  src/static_files.cpp
  src/websocket_session.cpp
)
target_include_directories(posetree_web_gateway PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(posetree_web_gateway PUBLIC posetree_client Boost::boost Threads::Threads
                      spdlog::spdlog PRIVATE nlohmann_json::nlohmann_json)
posetree_warnings(posetree_web_gateway)

add_executable(posetree-web src/posetree_web_main.cpp)
target_link_libraries(posetree-web PRIVATE posetree_web_gateway CLI11::CLI11)
posetree_warnings(posetree-web)
set_target_properties(posetree-web PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/web)
install(TARGETS posetree-web RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
