# The builder over MPI ranks: RankExchange over MPI (OpenMPI or MPICH). Only posetree-build links
# it; the daemon's link check forbids it, and without MPI at configure time it is left out.
add_library(posetree_distributed src/mpi_exchange.cpp)
target_include_directories(posetree_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(posetree_distributed PUBLIC posetree_abstraction PRIVATE MPI::MPI_CXX)
posetree_warnings(posetree_distributed)
