// The Stats handler: the daemon's counters and latencies, and its memory from /proc.
#include <atomic>
#include <cstdio>
#include <cstring>

#include "handlers.h"

namespace posetree::daemon::detail {
namespace {

// A "Vm...:  1234 kB" line of /proc/self/status, in KiB (0 where unreadable).
std::uint64_t proc_status_kib(const char* key) {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0;
  char line[256];
  unsigned long long value = 0;
  const std::size_t key_length = std::strlen(key);
  while (std::fgets(line, sizeof line, f)) {
    if (std::strncmp(line, key, key_length) == 0) {
      std::sscanf(line + key_length, ": %llu", &value);
      break;
    }
  }
  std::fclose(f);
  return value;
}

// A level that other threads move, as Stats reports it (never below 0).
std::uint64_t level(const std::atomic<std::int64_t>& value) {
  const std::int64_t v = value.load(std::memory_order_relaxed);
  return v > 0 ? static_cast<std::uint64_t>(v) : 0;
}

}  // namespace

Outcome handle_stats(const RequestStats& stats, Workspace& ws) {
  fb::FlatBufferBuilder& b = ws.builder;
  fb::Offset<pr::RequestStats> rows[kRequestTypes];
  for (int t = 0; t < kRequestTypes; ++t) {
    const RequestStats::Summary s = stats.summary(t);
    rows[t] = pr::CreateRequestStats(b, b.CreateString(request_type_name(t)), s.served, s.errors,
                                     s.p50_us, s.p99_us, s.p999_us);
  }
  const auto list = b.CreateVector(rows, kRequestTypes);
  using Event = RequestStats::Event;
  return done(pr::ResponseBody::StatsResponse,
              pr::CreateStatsResponse(
                  b, stats.uptime_s(), list, stats.reloads(), proc_status_kib("VmRSS"),
                  proc_status_kib("VmHWM"), stats.events(Event::kBusy),
                  stats.events(Event::kExpired), stats.events(Event::kDroppedReply),
                  stats.events(Event::kReloadRefused), stats.events(Event::kDetachedCopy),
                  level(stats.connections), stats.events(Event::kRefusedConnection),
                  stats.events(Event::kRefusedAuth), level(stats.queued_reply_bytes),
                  stats.events(Event::kRefusedReplyBytes), stats.events(Event::kDisconnected)));
}

}  // namespace posetree::daemon::detail
