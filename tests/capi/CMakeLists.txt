# The C API (libposetree.so) on the tiny index that daemon/tiny-index builds: its answers against
# the daemon's handler, its failures, many threads on one handle, no allocation per query, the
# example program, and the installed package from a separate build.
add_executable(posetree_capi_tests capi_support.cpp capi_browse_answers_test.cpp
               capi_search_answers_test.cpp capi_errors_test.cpp
               capi_threads_test.cpp ../service/served_contents.cpp)
target_include_directories(posetree_capi_tests PRIVATE ../service)
target_link_libraries(posetree_capi_tests PRIVATE posetree_test_main posetree_capi posetree_service
                      Threads::Threads)
target_compile_definitions(posetree_capi_tests PRIVATE
  POSETREE_DAEMON_TEST_INDEX="${POSETREE_DAEMON_TEST_INDEX}")
posetree_warnings(posetree_capi_tests)
catch_discover_tests(posetree_capi_tests EXTRA_ARGS --warn NoTests TEST_PREFIX "capi/"
                     PROPERTIES FIXTURES_REQUIRED daemon_index)

# ASan brings its own malloc, which this test's interposed one would bypass: left out there.
if(NOT POSETREE_SANITIZE)
  add_executable(posetree_capi_allocation_test capi_allocation_test.cpp)
  target_link_libraries(posetree_capi_allocation_test PRIVATE posetree_capi)
  posetree_warnings(posetree_capi_allocation_test)
  add_test(NAME capi/no-allocation-per-query
           COMMAND posetree_capi_allocation_test ${POSETREE_DAEMON_TEST_INDEX})
  set_tests_properties(capi/no-allocation-per-query PROPERTIES FIXTURES_REQUIRED daemon_index)
endif()

# The example finds the queried frame first and reports a bad clip as OUT_OF_RANGE.
add_test(NAME capi/example COMMAND posetree_c_example ${POSETREE_DAEMON_TEST_INDEX} 2 40)
set_tests_properties(capi/example PROPERTIES FIXTURES_REQUIRED daemon_index
  PASS_REGULAR_EXPRESSION "match 2:40 [^\n]* 0\\.0000\n.*clip 3: out of range")

add_test(NAME install/capi-package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/capi_package_test.sh ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${POSETREE_DAEMON_TEST_INDEX})
set_tests_properties(install/capi-package PROPERTIES FIXTURES_REQUIRED daemon_index)
