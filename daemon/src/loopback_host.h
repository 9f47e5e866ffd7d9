// Hosts that only this machine reaches, for the bind rule and for telling plain clients apart.
#pragma once

#include <string>

namespace posetree::daemon {

// True for 127.0.0.0/8, ::1, localhost and lo.
inline bool is_loopback_host(const std::string& host) {
  return host.rfind("127.", 0) == 0 || host == "::1" || host == "localhost" || host == "lo";
}

}  // namespace posetree::daemon
