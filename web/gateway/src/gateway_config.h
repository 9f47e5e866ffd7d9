// What posetree-web was started with, shared by every session.
#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <string>

#include "gateway_limits.h"

namespace posetree::web {

struct GatewayConfig {
  std::string endpoint;  // the daemon's ZeroMQ endpoint
  std::filesystem::path static_dir;
  int timeout_ms = 30000;                   // one request's wait for the daemon
  std::size_t max_frame_bytes = 16u << 20;  // beyond this the WebSocket is closed (1009)
  int max_sessions = 32;
  SharedLimits limits;
  std::atomic<int> sessions{0};
};

}  // namespace posetree::web
