// The daemon's bounds that the gateway enforces before forwarding, read from Info's limits_json.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace posetree::web {

struct GatewayLimits {
  // The daemon's defaults (daemon/include/posetree/daemon/limits.h) until Info says otherwise.
  std::size_t max_message_bytes = 4u << 20;
  std::uint32_t max_k = 1000;
  std::uint32_t max_list = 100000;
  std::uint32_t max_recluster = 2000;
  bool from_daemon = false;  // false: the defaults, no Info answered yet
};

// The limits in Info's `limits_json`; keys it lacks keep their defaults. Throws on bad JSON.
GatewayLimits parse_limits_json(const std::string& json);

}  // namespace posetree::web

#include <mutex>

namespace posetree::web {

// The limits every session checks against: the daemon's once one Info reply has given them.
class SharedLimits {
 public:
  GatewayLimits get() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return limits_;
  }
  void set(const GatewayLimits& limits) {
    std::lock_guard<std::mutex> lock(mutex_);
    limits_ = limits;
  }

 private:
  mutable std::mutex mutex_;
  GatewayLimits limits_;
};

}  // namespace posetree::web
