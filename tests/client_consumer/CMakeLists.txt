# An application outside posetree's tree that links the installed client library.
cmake_minimum_required(VERSION 3.20)
project(posetree_client_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(posetree 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE posetree::client)
