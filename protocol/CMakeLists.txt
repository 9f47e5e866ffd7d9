# The FlatBuffers schema of requests and responses, compiled to a header-only target.
find_package(FlatBuffers REQUIRED)

set(POSETREE_PROTOCOL_GEN ${CMAKE_CURRENT_BINARY_DIR}/include/posetree/protocol)
add_custom_command(
  OUTPUT ${POSETREE_PROTOCOL_GEN}/posetree_generated.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${POSETREE_PROTOCOL_GEN}
  COMMAND flatbuffers::flatc --cpp --scoped-enums -o ${POSETREE_PROTOCOL_GEN}
          ${CMAKE_CURRENT_SOURCE_DIR}/posetree.fbs
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/posetree.fbs
  COMMENT "flatc: protocol/posetree.fbs")
add_custom_target(posetree_protocol_header DEPENDS ${POSETREE_PROTOCOL_GEN}/posetree_generated.h)

add_library(posetree_protocol INTERFACE)
add_dependencies(posetree_protocol posetree_protocol_header)
target_include_directories(posetree_protocol INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(posetree_protocol INTERFACE flatbuffers::flatbuffers)
set_target_properties(posetree_protocol PROPERTIES EXPORT_NAME protocol)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/posetree/protocol/protocol.h
              ${CMAKE_CURRENT_SOURCE_DIR}/include/posetree/protocol/aligned_message.h
              ${CMAKE_CURRENT_SOURCE_DIR}/include/posetree/protocol/verified_request.h
              ${POSETREE_PROTOCOL_GEN}/posetree_generated.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/posetree/protocol)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/posetree.fbs DESTINATION ${CMAKE_INSTALL_DATADIR}/posetree)
