#include "index_lease.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <string>

namespace posetree::daemon {

Status take_read_lease(const ServedIndex& index) {
  const int fd = index.file_descriptor();
  if (fd < 0) return Error{index.path() + ": a private copy has no file to lease"};
  // F_SETSIG makes the break signal carry the descriptor, so a stale index's break is told apart.
  if (::fcntl(fd, F_SETSIG, kLeaseBreakSignal) != 0 || ::fcntl(fd, F_SETOWN, ::getpid()) != 0 ||
      ::fcntl(fd, F_SETLEASE, F_RDLCK) != 0)
    return Error{index.path() + ": no read lease (" + std::strerror(errno) +
                 "): overwriting it in place would crash the daemon; replace it by rename"};
  return Ok{};
}

}  // namespace posetree::daemon
