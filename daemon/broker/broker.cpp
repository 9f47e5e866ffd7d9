// posetree-broker: its sockets, keys and signals, and the loop that takes messages from both
// sides (what it does with them: broker_routing).
#include "broker.h"

#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <memory>

#include <spdlog/spdlog.h>
#include <zmq.hpp>

#include "broker_routing.h"
#include "connection_monitor.h"
#include "front_end_security.h"
#include "message_frames.h"
#include "posetree/core/atomic_file.h"
#include "replica_set.h"
#include "request_table.h"
#include "zap_handler.h"

namespace posetree::broker {
namespace {

namespace fb = flatbuffers;
using std::chrono::milliseconds;

void configure_frontend(zmq::socket_t& s, const BrokerOptions& o, const std::string& secret) {
  s.set(zmq::sockopt::linger, 0);
  s.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(4 * o.max_message_bytes));
  s.set(zmq::sockopt::sndhwm, static_cast<int>(o.max_queued_replies));
  s.set(zmq::sockopt::rcvhwm, static_cast<int>(o.max_unread_requests));
  s.set(zmq::sockopt::router_mandatory, 1);
  s.set(zmq::sockopt::zap_domain, daemon::kZapDomain);
  if (!secret.empty()) {
    s.set(zmq::sockopt::curve_server, 1);
    s.set(zmq::sockopt::curve_secretkey, secret);
  }
}

void configure_backend(zmq::socket_t& s, const BrokerOptions& o, const std::string& secret) {
  s.set(zmq::sockopt::linger, 0);
  // Replies are as big as the daemon makes them (a Clip of 20,000 frames: 3.8 MB).
  s.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(64 * o.max_message_bytes));
  s.set(zmq::sockopt::sndhwm, 100000);  // credits bound what each replica is sent
  s.set(zmq::sockopt::rcvhwm, 100000);
  s.set(zmq::sockopt::router_mandatory, 1);
  if (!o.replica_keys.empty()) {
    s.set(zmq::sockopt::zap_domain, daemon::kZapDomain);
    s.set(zmq::sockopt::curve_server, 1);
    s.set(zmq::sockopt::curve_secretkey, secret);
  }
}

// The same rules as posetreed's front end: beyond loopback only with CURVE or --insecure.
Result<client::CurveKeyFile> frontend_keys(const BrokerOptions& o) {
  daemon::ServerOptions as_server;
  as_server.bind = o.bind;
  as_server.curve_server_key = o.curve_server_key;
  as_server.authorized_keys = o.authorized_keys;
  as_server.insecure = o.insecure;
  if (!o.replica_keys.empty() && o.curve_server_key.empty())
    return Error{"--replica-keys " + o.replica_keys +
                 " needs --curve-server-key (keys are checked in the CURVE handshake)"};
  if (!daemon::is_loopback_endpoint(o.backend) && o.replica_keys.empty() && !o.insecure)
    return Error{"--backend " + o.backend +
                 " is reachable from other machines: give --curve-server-key FILE and "
                 "--replica-keys FILE (replicas then need --broker-public and --replica-key), "
                 "or --insecure on a network you trust"};
  return daemon::front_end_keys(as_server);
}

// Takes up to 64 messages that wait on `socket`, the first of them known to be there.
void take_waiting(Broker& b, zmq::socket_t& socket, void (*take)(Broker&)) {
  constexpr int kBatch = 64;
  take(b);
  for (int n = 1; n < kBatch && (socket.get(zmq::sockopt::events) & ZMQ_POLLIN); ++n) take(b);
}

// SIGHUP: a key list is read again; one that does not read keeps the previous keys.
void reload_keys(const std::string& path, std::shared_ptr<const daemon::KeySet>& keys,
                 daemon::ZapHandler& zap) {
  if (path.empty()) return;
  Result<std::shared_ptr<const daemon::KeySet>> read = daemon::read_key_set(path);
  if (!read) {
    spdlog::error("{}; keeping the previous keys", read.error().message);
    return;
  }
  zap.authorize(read.value());
  keys = read.value();
  spdlog::info("keys: {} from {}", keys->size(), path);
}

int serve(Broker& b, int signal_fd, daemon::ZapHandler& zap, daemon::ZapHandler& replica_zap) {
  std::array<zmq::pollitem_t, 3> items = {{{b.frontend.handle(), 0, ZMQ_POLLIN, 0},
                                           {b.backend.handle(), 0, ZMQ_POLLIN, 0},
                                           {nullptr, signal_fd, ZMQ_POLLIN, 0}}};
  for (;;) {
    try {
      zmq::poll(items.data(), items.size(), poll_wait(b, Clock::now()));
      // Replies first: they free replicas for the requests behind them. Whatever else waits is
      // taken in the same wakeup (a bounded batch, so neither side starves the other).
      if (items[1].revents & ZMQ_POLLIN) take_waiting(b, b.backend, take_replica_message);
      if (items[0].revents & ZMQ_POLLIN) take_waiting(b, b.frontend, take_client_request);
      keep_time(b, Clock::now());
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      spdlog::error("brokering failed: {}", e.what());
    }
    if (!(items[2].revents & ZMQ_POLLIN)) continue;
    signalfd_siginfo info{};
    if (read(signal_fd, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) continue;
    if (info.ssi_signo != SIGHUP) {
      spdlog::info("signal {}: stopping; {}", info.ssi_signo, b.counts.summary());
      return 0;
    }
    reload_keys(b.options.authorized_keys, b.keys, zap);
    reload_keys(b.options.replica_keys, b.replica_keys, replica_zap);
  }
}

}  // namespace

int run_broker(const BrokerOptions& options) {
  sigset_t signals;
  sigemptyset(&signals);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before any thread starts: they inherit it
  const int signal_fd = signalfd(-1, &signals, SFD_CLOEXEC);
  if (signal_fd < 0) {
    spdlog::error("signalfd failed");
    return 1;
  }
  const Result<client::CurveKeyFile> keys = frontend_keys(options);
  Result<std::shared_ptr<const daemon::KeySet>> authorized =
      daemon::read_key_set(options.authorized_keys);
  Result<std::shared_ptr<const daemon::KeySet>> replica_keys =
      daemon::read_key_set(options.replica_keys);
  if (!keys || !authorized || !replica_keys) {
    spdlog::error("{}", !keys         ? keys.error().message
                        : !authorized ? authorized.error().message
                                      : "--replica-keys: " + replica_keys.error().message);
    close(signal_fd);
    return 2;
  }
  // Each side has a context of its own, so each has its own ZAP handler and key list.
  zmq::context_t context(1), backend_context(1);
  daemon::RequestStats stats, backend_stats;  // the ZAP handlers' and the monitor's counts
  daemon::ZapHandler zap(context, stats, options.max_connections);
  daemon::ZapHandler replica_zap(backend_context, backend_stats, options.max_connections);
  zap.authorize(authorized.value());
  replica_zap.authorize(replica_keys.value());
  zmq::socket_t frontend(context, zmq::socket_type::router);
  zmq::socket_t backend(backend_context, zmq::socket_type::router);
  daemon::ConnectionMonitor monitor(context, frontend, stats);
  std::string front_endpoint, back_endpoint;
  try {
    configure_frontend(frontend, options, keys.value().secret_key);
    configure_backend(backend, options, keys.value().secret_key);
    frontend.bind(options.bind);
    backend.bind(options.backend);
    front_endpoint = frontend.get(zmq::sockopt::last_endpoint);
    back_endpoint = backend.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t& e) {
    spdlog::error("cannot bind {} and {}: {}", options.bind, options.backend, e.what());
    frontend.close();
    backend.close();
    context.shutdown();
    backend_context.shutdown();
    close(signal_fd);
    return 1;
  }
  const auto expiry = milliseconds(options.heartbeat_ms) * options.liveness;
  Broker b{options,
           frontend,
           backend,
           ReplicaSet(options.build_id, expiry),
           RequestTable(options.max_queued, options.max_in_flight_per_client),
           authorized.value(),
           replica_keys.value(),
           {},
           1,
           fb::FlatBufferBuilder(512),
           {},
           Clock::now()};
  spdlog::info("broker: clients on {}, replicas on {}{}{}", front_endpoint, back_endpoint,
               keys.value().secret_key.empty() ? "" : ", CURVE for clients",
               options.replica_keys.empty() ? "" : " and replicas");
  if (!options.ready_file.empty()) {
    if (const Status written =
            write_file_atomically(options.ready_file, front_endpoint + "\n" + back_endpoint + "\n");
        !written)
      spdlog::error("{}", written.error().message);
  }
  const int code = serve(b, signal_fd, zap, replica_zap);
  frontend.close();
  backend.close();
  context.shutdown();
  backend_context.shutdown();
  zap.join();
  replica_zap.join();
  monitor.join();
  close(signal_fd);
  return code;
}

}  // namespace posetree::broker
