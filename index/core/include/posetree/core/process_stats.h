// Wall time and peak memory of this process, for the tools' summaries and benchmarks.
#pragma once

#include <chrono>

namespace posetree {

// Peak resident set size of this process so far, in MiB.
double peak_rss_mib();

// Per-stage peaks (Linux): reset_peak_rss() lowers the high-water mark to the current resident
// size (/proc/self/clear_refs), so peak_rss_since_reset_mib() (VmHWM) after a stage is that stage's
// peak. The reset lowers what peak_rss_mib() reports too: callers keep the process's maximum.
// Both report failure (false, or a negative value) where /proc does not allow it.
bool reset_peak_rss();
double peak_rss_since_reset_mib();

// Seconds since construction.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace posetree
