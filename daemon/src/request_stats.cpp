#include "posetree/daemon/request_stats.h"

#include <cmath>

namespace posetree::daemon {
namespace {

// Bucket b holds latencies in [2^(b/8), 2^((b+1)/8)) nanoseconds.
int bucket_of(double seconds) {
  const double ns = seconds * 1e9;
  if (!(ns >= 1)) return 0;
  const int b = static_cast<int>(std::floor(8 * std::log2(ns)));
  return b < RequestStats::kBuckets ? b : RequestStats::kBuckets - 1;
}

double bucket_upper_us(int b) {
  return std::exp2((b + 1) / 8.0) / 1e3;
}

}  // namespace

RequestStats::RequestStats() : start_(std::chrono::steady_clock::now()) {}

void RequestStats::record(int type, bool ok, double seconds) {
  PerType& t = types_[type >= 0 && type < kRequestTypes ? type : 0];
  t.served.fetch_add(1, std::memory_order_relaxed);
  if (!ok) t.errors.fetch_add(1, std::memory_order_relaxed);
  t.buckets[bucket_of(seconds)].fetch_add(1, std::memory_order_relaxed);
}

RequestStats::Summary RequestStats::summary(int type) const {
  const PerType& t = types_[type];
  Summary s;
  s.served = t.served.load(std::memory_order_relaxed);
  s.errors = t.errors.load(std::memory_order_relaxed);
  std::uint64_t counts[kBuckets];
  std::uint64_t total = 0;
  for (int b = 0; b < kBuckets; ++b)
    total += counts[b] = t.buckets[b].load(std::memory_order_relaxed);
  if (total == 0) return s;
  // Percentiles as the upper edge of their bucket: within 9 % above the true value.
  const auto percentile = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
      seen += counts[b];
      if (seen >= rank && counts[b] > 0) return bucket_upper_us(b);
    }
    return bucket_upper_us(kBuckets - 1);
  };
  s.p50_us = percentile(0.50);
  s.p99_us = percentile(0.99);
  s.p999_us = percentile(0.999);
  return s;
}

double RequestStats::uptime_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

const char* request_type_name(int type) {
  if (type <= 0 || type >= kRequestTypes) return "invalid";
  static const char* const kNames[] = {"invalid", "info",      "tree",  "center", "region",
                                       "knn",     "recluster", "poses", "clip",   "stats"};
  static_assert(sizeof kNames / sizeof kNames[0] == kRequestTypes);
  return kNames[type];
}

}  // namespace posetree::daemon
