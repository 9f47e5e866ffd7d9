// The ZeroMQ side of posetreed: a ROUTER front end, worker threads, signals and reload.
#pragma once

#include <string>

#include "posetree/daemon/limits.h"

namespace posetree::daemon {

struct ServerOptions {
  std::string index_path;
  std::string bind;  // a ZeroMQ endpoint; "tcp://127.0.0.1:*" picks a free port
  int threads = 2;   // workers
  // When >= 0, the front end (the main loop and ZeroMQ's I/O thread) runs on this CPU, so that
  // handing a message between the two never wakes another core; the workers run on any.
  int front_end_cpu = -1;
  std::string ready_file;  // when set, the bound endpoint is written here once serving
  // CURVE: the server's key-pair file and the clients' public keys (reloaded on SIGHUP); a bind
  // beyond loopback without a key refuses to start unless `insecure`.
  std::string curve_server_key;
  std::string authorized_keys;
  bool insecure = false;
  // A replica behind posetree-broker: connect to this back end instead of binding (see
  // replica_link.h); heartbeats this often.
  std::string replica_of;
  int heartbeat_ms = 250;
  std::string broker_public;  // CURVE to the broker: its public-key file and this replica's pair
  std::string replica_key;
  Limits limits;
};

// Loads the index and serves until SIGINT or SIGTERM; SIGHUP reloads the index file. Returns the
// process exit code (non-zero when the index cannot be loaded or the endpoint not bound).
int run_server(const ServerOptions& options);

}  // namespace posetree::daemon
