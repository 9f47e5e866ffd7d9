# A C program outside posetree's build that finds the installed C API (find_package(posetree_c)).
cmake_minimum_required(VERSION 3.20)
project(posetree_c_consumer LANGUAGES C)
find_package(posetree_c 0.1 REQUIRED)
add_executable(consumer ${EXAMPLE_SOURCE})
set_target_properties(consumer PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
target_link_libraries(consumer PRIVATE posetree::c)
