// Who may reach the front end: a bind beyond loopback needs CURVE (or an explicit --insecure),
// and the keys come from files (posetree keygen).
#pragma once

#include <memory>
#include <string>

#include "posetree/client/curve_keys.h"
#include "posetree/core/result.h"
#include "posetree/daemon/server.h"
#include "zap_handler.h"

namespace posetree::daemon {

// True for endpoints only this machine reaches: tcp on 127.0.0.0/8, ::1, localhost or lo; ipc
// (file permissions guard it) and inproc.
bool is_loopback_endpoint(const std::string& endpoint);

// The server's key pair, or nothing (empty keys) for a plain front end; an error when the options
// do not fit together (a non-loopback bind without a key or --insecure, keys without CURVE, ...).
Result<client::CurveKeyFile> front_end_keys(const ServerOptions& options);

// The authorized-keys file as a set (null when `path` is empty: any CURVE key may connect).
Result<std::shared_ptr<const KeySet>> read_key_set(const std::string& path);

}  // namespace posetree::daemon
