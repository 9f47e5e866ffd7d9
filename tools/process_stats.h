// Wall time and peak memory of this process, for the tools' summaries and benchmarks.
#pragma once

#include <chrono>

namespace posetree {

// Peak resident set size of this process so far, in MiB.
double peak_rss_mib();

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
