// posetree-broker: one endpoint in front of several posetreed replicas of the same index.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "broker.h"

int main(int argc, char** argv) {
  posetree::broker::BrokerOptions o;
  std::string log_level = "info";
  CLI::App app{
      "posetree-broker: load-balances clients over posetreed replicas (posetreed --replica-of), "
      "dropping a replica that misses its heartbeats"};
  app.add_option("--bind", o.bind, "The clients' endpoint")->capture_default_str();
  app.add_option("--backend", o.backend, "Where replicas connect (posetreed --replica-of)")
      ->capture_default_str();
  app.add_option("--ready-file", o.ready_file,
                 "Write the bound endpoints here once serving: clients', then replicas'");
  app.add_option("--build-id", o.build_id,
                 "Accept only replicas of this index: its build id (posetree info), or the "
                 "BUILD/DIGEST the broker logs (default: the first replica's)");
  app.add_option("--heartbeat-ms", o.heartbeat_ms, "Heartbeat period (give replicas the same)")
      ->capture_default_str()
      ->check(CLI::Range(10, 10000));
  app.add_option("--liveness", o.liveness, "Heartbeats a replica may miss before it is dropped")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--queue-timeout-ms", o.queue_timeout_ms,
                 "Longest wait for a replica with room; then the request gets Unavailable")
      ->capture_default_str()
      ->check(CLI::Range(1, 3600000));
  app.add_option("--request-timeout-ms", o.request_timeout_ms,
                 "A request without a client timeout is forgotten after this long at a replica")
      ->capture_default_str()
      ->check(CLI::Range(1, 86400000));
  app.add_option("--max-queued", o.max_queued, "Requests waiting for a replica before Busy")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--max-in-flight-per-client", o.max_in_flight_per_client,
                 "One client's requests queued or with replicas before Busy")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-message-bytes", o.max_message_bytes,
                 "Largest request (beyond 4x, a client is dropped unread)")
      ->capture_default_str();
  app.add_option("--max-queued-replies", o.max_queued_replies,
                 "Unread replies kept per client; beyond, replies are dropped")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-unread-requests", o.max_unread_requests,
                 "Requests a client may have waiting unread; beyond, its connection is not read")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-connections", o.max_connections,
                 "Open client connections; beyond, new ones are closed at the handshake")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--curve-server-key", o.curve_server_key,
                 "CURVE key-pair file for the clients' side (posetree keygen); required for a "
                 "bind beyond loopback unless --insecure");
  app.add_option("--authorized-keys", o.authorized_keys,
                 "Client public keys allowed to connect, one a line (reloaded on SIGHUP)");
  app.add_option("--replica-keys", o.replica_keys,
                 "Replica public keys allowed on the back end, one a line: CURVE there too "
                 "(replicas give --broker-public and --replica-key; reloaded on SIGHUP)");
  app.add_flag("--insecure", o.insecure,
               "Allow binds beyond loopback without CURVE: anyone who reaches them reads the "
               "library, or serves as a replica");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  return posetree::broker::run_broker(o);
}
