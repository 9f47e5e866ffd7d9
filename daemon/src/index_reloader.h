// Reloading the served index (SIGHUP) and leaving a file that is overwritten in place, for the
// main loop: the new index is loaded and checked on a thread of its own, then swapped in.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "posetree/core/result.h"
#include "server_state.h"

namespace posetree::daemon {

// Loads the index on a thread of its own (the deep check reads the whole file), so the main
// loop keeps answering; the main loop swaps the result in when the eventfd says it is there.
class Reloader {
 public:
  explicit Reloader(int event_fd) : event_fd_(event_fd) {}
  // A load that never ends (a FIFO, a hung NFS server) must not keep the daemon from stopping:
  // the thread owns what it touches and is left behind.
  ~Reloader() {
    if (thread_.joinable()) thread_.detach();
  }
  bool busy() const { return thread_.joinable(); }
  // Starts loading `path`; the event descriptor is written once the result is there.
  void start(const std::string& path);
  // The loaded index or why it was refused (after the event descriptor was written).
  Result<std::shared_ptr<const ServedIndex>> finish();

 private:
  struct Slot {
    std::optional<Result<std::shared_ptr<const ServedIndex>>> result;
  };
  int event_fd_;
  std::shared_ptr<Slot> slot_;
  std::thread thread_;
};

// Serves `next` from now on; requests in flight finish on the index they started with.
void swap_in(Shared& shared, std::shared_ptr<const ServedIndex> next);

// Swaps in what `reloader` loaded from `path`, or keeps serving the previous index (logged).
void finish_reload(const std::string& path, Shared& shared, Reloader& reloader);

// A writer opened the mapped file with descriptor `fd`: serve a private copy, and let the writer
// go once no request reads the mapping any more (the old index's last owner closes the leased
// descriptor).
void detach_from_file(Shared& shared, int fd);

}  // namespace posetree::daemon
