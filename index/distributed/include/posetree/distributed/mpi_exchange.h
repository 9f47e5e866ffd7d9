// The builder's ranks over MPI: a RankExchange on MPI_COMM_WORLD, and MPI's lifetime.
#pragma once

#include <memory>

#include "posetree/abstraction/rank_exchange.h"

namespace posetree {

// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun): only then is MPI
// initialized, so that a plain run never touches it (nor needs its runtime).
bool launched_by_mpi();

// MPI_Init on construction and MPI_Finalize on destruction; ranks() is the world's. One a process.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  RankExchange& exchange() { return *exchange_; }
  // Ends every rank's job at once (one rank's error would leave the others waiting).
  [[noreturn]] static void abort_all(int code);

 private:
  std::unique_ptr<RankExchange> exchange_;
};

}  // namespace posetree
