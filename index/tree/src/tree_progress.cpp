#include "posetree/tree/tree_progress.h"

#include <algorithm>
#include <cstdio>
#include <utility>

namespace posetree {
namespace {

// "42 s", "3.5 min", "2.1 h".
std::string duration_text(double s) {
  char text[32];
  if (s < 120) {
    std::snprintf(text, sizeof text, "%.0f s", s);
  } else if (s < 7200) {
    std::snprintf(text, sizeof text, "%.1f min", s / 60);
  } else {
    std::snprintf(text, sizeof text, "%.1f h", s / 3600);
  }
  return text;
}

}  // namespace

TreeProgressPrinter::TreeProgressPrinter(std::function<void(const std::string&)> sink,
                                         double interval_s)
    : sink_(std::move(sink)), interval_s_(interval_s), begun_(Clock::now()), last_(begun_) {}

void TreeProgressPrinter::operator()(const TreeProgress& p) {
  const Clock::time_point now = Clock::now();
  if (p.step != step_) {
    step_ = std::string(p.step);
    begun_ = now;
    shown_ = false;
  }
  const bool finished = p.done >= p.total;
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const double elapsed = std::chrono::duration<double>(now - begun_).count();
  // A step just begun has no rate yet: it is shown once it has run for a second (or the interval).
  const bool due = since_last >= interval_s_ && elapsed >= std::min(1.0, interval_s_);
  if (!(due || (finished && shown_))) return;
  const double rate = elapsed > 0 ? static_cast<double>(p.done) / elapsed : 0;
  const double share = p.total > 0 ? 100.0 * static_cast<double>(p.done) / p.total : 100.0;
  const double worked = p.share >= 0 ? p.share : share / 100;
  char text[256];
  if (finished) {
    std::snprintf(text, sizeof text, "  %s: %lld/%lld done in %s\n", step_.c_str(),
                  static_cast<long long>(p.done), static_cast<long long>(p.total),
                  duration_text(elapsed).c_str());
  } else {
    const std::string left =
        worked > 0 ? "about " + duration_text(elapsed * (1 - worked) / worked) + " left"
                   : "time left unknown";
    std::snprintf(text, sizeof text, "  %s: %lld/%lld (%.1f %%), %.4g/s, %s\n", step_.c_str(),
                  static_cast<long long>(p.done), static_cast<long long>(p.total), share, rate,
                  left.c_str());
  }
  sink_(text);
  last_ = now;
  shown_ = !finished;
}

}  // namespace posetree
