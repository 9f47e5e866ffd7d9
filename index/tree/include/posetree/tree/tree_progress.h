// Progress of the tree stage's long loops (quartets, wQMC), and a printer of lines about it.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace posetree {

// Where a long step stands: `done` of `total` units (rows, pairs of pairs, cuts).
struct TreeProgress {
  std::string_view step;  // e.g. "quartets j2jd: distances", "wqmc: cuts"
  std::int64_t done = 0;
  std::int64_t total = 0;
  // The estimated share of the step's work done, where units differ in cost (wQMC's cuts: a cut
  // of m taxa costs about m^2); -1: done / total. The time left comes from it.
  double share = -1;
};

// Called often from the calling thread while the work advances (throttle in the callback).
using TreeProgressCallback = std::function<void(const TreeProgress&)>;

// Turns progress into lines "step: done/total (p %), rate/s, about T left" for `sink`, at most
// one every `interval_s` seconds, plus a last line for a step that was shown when it ends.
class TreeProgressPrinter {
 public:
  TreeProgressPrinter(std::function<void(const std::string&)> sink, double interval_s = 3.0);
  void operator()(const TreeProgress& progress);
  // A callback that reports to this printer (which must outlive it).
  TreeProgressCallback callback() {
    return [this](const TreeProgress& p) { (*this)(p); };
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::function<void(const std::string&)> sink_;
  double interval_s_;
  std::string step_;         // the step being timed
  Clock::time_point begun_;  // when it began
  Clock::time_point last_;   // the last line printed
  bool shown_ = false;       // whether a line of this step was printed
};

}  // namespace posetree
