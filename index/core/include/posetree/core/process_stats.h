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

// Asks glibc to keep freed heap memory for reuse: blocks up to 64 MiB come from the heap and up
// to 256 MiB of free memory stays there. Training reallocates its tapes every step (their sizes
// follow the step's segments); by default glibc gave those pages back and faulted them in again,
// a sixth of training's CPU time. Process-wide, so the tools call it, not the libraries; a no-op
// off glibc.
void keep_freed_memory();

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
