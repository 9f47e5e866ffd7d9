// The ranks posetree-build runs on: MPI's world when mpirun (or another launcher) started it and
// MPI was there at build time, else this process alone.
#pragma once

#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

// Called first in main (MPI_Init under a launcher); false, with a message on stderr, when a
// launcher started several copies of a builder built without MPI (each would do all the work).
bool start_builder_ranks(int* argc, char*** argv);
// MPI_Finalize when it was initialized; last in main.
void finish_builder_ranks();

RankExchange& builder_ranks();

// Where rank r of several writes files or prints results: only rank 0.
inline bool is_lead_rank() {
  return builder_ranks().rank() == 0;
}

}  // namespace posetree
