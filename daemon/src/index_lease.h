// A read lease on the mapped index file: an in-place overwrite (cp over it, O_TRUNC) then waits
// until the daemon has moved to a private copy, instead of pulling pages from under the mapping.
#pragma once

#include <csignal>

#include "posetree/core/result.h"
#include "posetree/daemon/served_index.h"

namespace posetree::daemon {

// The signal the kernel sends when a writer opens the leased file (its siginfo names the fd).
inline constexpr int kLeaseBreakSignal = SIGIO;

// Takes a read lease on `index`'s file, delivered as kLeaseBreakSignal to this process. Fails
// where leases are refused (another owner without CAP_LEASE, NFS, the file already open for
// writing); the caller logs that and serves unprotected.
Status take_read_lease(const ServedIndex& index);

}  // namespace posetree::daemon
