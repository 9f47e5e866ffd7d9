#include "index_reloader.h"

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <spdlog/spdlog.h>

#include "index_lease.h"

namespace posetree::daemon {

using Event = RequestStats::Event;

void Reloader::start(const std::string& path) {
  slot_ = std::make_shared<Slot>();
  thread_ = std::thread([slot = slot_, path, fd = dup(event_fd_)] {
    slot->result.emplace(ServedIndex::load(path));
    const std::uint64_t one = 1;
    if (write(fd, &one, sizeof one) != sizeof one) spdlog::error("reload: eventfd write failed");
    close(fd);
  });
  // Started from a main loop pinned with --front-end-cpu: the deep check runs on any CPU.
  cpu_set_t every;
  CPU_ZERO(&every);
  for (long c = 0; c < sysconf(_SC_NPROCESSORS_ONLN) && c < CPU_SETSIZE; ++c) CPU_SET(c, &every);
  pthread_setaffinity_np(thread_.native_handle(), sizeof every, &every);
}

Result<std::shared_ptr<const ServedIndex>> Reloader::finish() {
  std::uint64_t value = 0;
  if (read(event_fd_, &value, sizeof value) != sizeof value)
    spdlog::error("reload: eventfd read failed");
  thread_.join();
  Result<std::shared_ptr<const ServedIndex>> loaded = std::move(*slot_->result);
  slot_.reset();
  return loaded;
}

void swap_in(Shared& shared, std::shared_ptr<const ServedIndex> next) {
  if (next->file_descriptor() >= 0) {
    if (const Status leased = take_read_lease(*next); !leased)
      spdlog::warn("{}", leased.error().message);
  }
  std::atomic_store(&shared.index, std::move(next));
}

void finish_reload(const std::string& path, Shared& shared, Reloader& reloader) {
  Result<std::shared_ptr<const ServedIndex>> next = reloader.finish();
  if (!next) {
    shared.stats.count(Event::kReloadRefused);
    spdlog::error("reload refused, still serving the previous index: {}", next.error().message);
    return;
  }
  const std::shared_ptr<const ServedIndex> loaded = next.value();
  swap_in(shared, loaded);
  shared.stats.record_reload();
  spdlog::info("reloaded {}: {} frames, {} exemplars, {} clips", path, loaded->frame_count(),
               loaded->exemplar_count(), loaded->clip_count());
}

void detach_from_file(Shared& shared, int fd) {
  const std::shared_ptr<const ServedIndex> current = std::atomic_load(&shared.index);
  if (current->file_descriptor() != fd) return;  // an older index, released as requests finish
  Result<std::shared_ptr<const ServedIndex>> copy = current->private_copy();
  if (!copy) {
    spdlog::error("{} is being overwritten in place and no private copy could be made: {}",
                  current->path(), copy.error().message);
    return;
  }
  std::atomic_store(&shared.index, copy.value());
  shared.stats.count(Event::kDetachedCopy);
  spdlog::warn(
      "{} is being overwritten in place: serving a private copy of it until SIGHUP "
      "(replace index files by rename, then SIGHUP)",
      current->path());
}

}  // namespace posetree::daemon
