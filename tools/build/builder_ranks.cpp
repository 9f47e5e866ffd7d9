#include "builder_ranks.h"

#include <cstdio>
#include <cstdlib>
#include <memory>

#ifdef POSETREE_WITH_MPI
#include "posetree/distributed/mpi_exchange.h"
#endif

namespace posetree {
namespace {

LocalExchange alone;
#ifdef POSETREE_WITH_MPI
std::unique_ptr<MpiSession> session;
#endif

#ifndef POSETREE_WITH_MPI
// The world size a launcher announced (OpenMPI, MPICH), or 1.
long launched_size() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* text = std::getenv(v)) return std::strtol(text, nullptr, 10);
  }
  return 1;
}
#endif

}  // namespace

bool start_builder_ranks([[maybe_unused]] int* argc, [[maybe_unused]] char*** argv) {
#ifdef POSETREE_WITH_MPI
  if (launched_by_mpi()) session = std::make_unique<MpiSession>(argc, argv);
  return true;
#else
  if (launched_size() > 1) {
    std::fprintf(stderr,
                 "error: posetree-build was built without MPI (no MPI at configure time, or "
                 "-DPOSETREE_MPI=OFF); run it without mpirun\n");
    return false;
  }
  return true;
#endif
}

void finish_builder_ranks() {
#ifdef POSETREE_WITH_MPI
  session.reset();
#endif
}

RankExchange& builder_ranks() {
#ifdef POSETREE_WITH_MPI
  if (session) return session->exchange();
#endif
  return alone;
}

}  // namespace posetree
