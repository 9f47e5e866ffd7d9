#include "front_end_security.h"

#include <spdlog/spdlog.h>

#include "loopback_host.h"

namespace posetree::daemon {

bool is_loopback_endpoint(const std::string& endpoint) {
  if (endpoint.rfind("ipc://", 0) == 0 || endpoint.rfind("inproc://", 0) == 0) return true;
  if (endpoint.rfind("tcp://", 0) != 0) return false;
  std::string host = endpoint.substr(6, endpoint.rfind(':') - 6);
  if (const auto semicolon = host.find(';'); semicolon != std::string::npos)
    host = host.substr(semicolon + 1);  // "source;destination": the bind is the destination
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  return is_loopback_host(host);
}

Result<client::CurveKeyFile> front_end_keys(const ServerOptions& options) {
  const bool loopback = is_loopback_endpoint(options.bind);
  if (!options.replica_of.empty() && !is_loopback_endpoint(options.replica_of) &&
      options.broker_public.empty()) {
    if (!options.insecure)
      return Error{"--replica-of " + options.replica_of +
                   " is on another machine: give --broker-public FILE and --replica-key FILE "
                   "(CURVE to a broker with --replica-keys), or --insecure on a network you trust"};
    spdlog::warn("--insecure: requests and replies to the broker at {} pass unencrypted",
                 options.replica_of);
  }
  if (options.curve_server_key.empty()) {
    if (!options.authorized_keys.empty())
      return Error{"--authorized-keys " + options.authorized_keys +
                   " needs --curve-server-key (keys are checked in the CURVE handshake)"};
    if (!loopback && !options.insecure)
      return Error{"--bind " + options.bind +
                   " is reachable from other machines: give --curve-server-key FILE (make one "
                   "with `posetree keygen --out NAME`) and --authorized-keys FILE, or --insecure "
                   "to serve the library to anyone who reaches the port"};
    if (!loopback)
      spdlog::warn(
          "--insecure: serving {} without authentication or encryption; anyone who "
          "reaches it reads the whole library",
          options.bind);
    return client::CurveKeyFile{};
  }
  if (!client::curve_available())
    return Error{"--curve-server-key: this libzmq has no CURVE support (built without libsodium)"};
  client::CurveKeyFile keys = client::read_curve_key_file(options.curve_server_key, true);
  if (!keys.ok()) return Error{"--curve-server-key: " + keys.error};
  if (options.authorized_keys.empty())
    spdlog::warn(
        "CURVE without --authorized-keys: traffic is encrypted, but any client that "
        "knows the server's public key may connect");
  return keys;
}

Result<std::shared_ptr<const KeySet>> read_key_set(const std::string& path) {
  if (path.empty()) return std::shared_ptr<const KeySet>();
  const client::AuthorizedKeys read = client::read_authorized_keys(path);
  if (!read.ok()) return Error{"--authorized-keys: " + read.error};
  auto keys = std::make_shared<KeySet>(read.public_keys.begin(), read.public_keys.end());
  return std::shared_ptr<const KeySet>(std::move(keys));
}

}  // namespace posetree::daemon
