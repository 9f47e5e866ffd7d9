// posetreed: serves one index file over ZeroMQ until SIGINT or SIGTERM; SIGHUP reloads it.
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "posetree/daemon/server.h"
#include "posetree/protocol/protocol.h"

namespace {

// glibc gives the heap's free top back to the system beyond 128 KiB, so a request whose buffers
// (a Recluster's matrices, a Tree reply) free the top faulted the same pages in again next time:
// microseconds each in a VM. Kept up to 8 MiB an arena; blocks up to 4 MiB come from the heap.
void keep_freed_memory() {
#if defined(M_TRIM_THRESHOLD) && defined(M_MMAP_THRESHOLD)
  mallopt(M_TRIM_THRESHOLD, 8 << 20);
  mallopt(M_MMAP_THRESHOLD, 4 << 20);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
  posetree::daemon::ServerOptions options;
  options.bind = posetree::protocol::kDefaultEndpoint;
  std::string log_level = "info";
  CLI::App app{"posetreed: the posetree query daemon (ZeroMQ + FlatBuffers)"};
  app.add_option("--index", options.index_path, "The index file to serve (posetree-build index)")
      ->required();
  CLI::Option* bind =
      app.add_option("--bind", options.bind, "ZeroMQ endpoint (loopback by default)")
          ->capture_default_str();
  app.add_option("--threads", options.threads,
                 "Worker threads (the main loop answers the cheap requests itself)")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  app.add_option("--ready-file", options.ready_file,
                 "Write the bound endpoint here once serving (for scripts and tests)");
  app.add_option("--max-message-bytes", options.limits.max_message_bytes,
                 "Largest request accepted")
      ->capture_default_str();
  app.add_option("--max-recluster", options.limits.max_recluster,
                 "Most motions one Recluster may cluster")
      ->capture_default_str();
  app.add_option("--max-recluster-work", options.limits.max_recluster_work,
                 "Most AP updates (motions^2 x iterations) one Recluster may do")
      ->capture_default_str();
  app.add_option("--max-queued", options.limits.max_queued,
                 "Requests waiting for a worker before Busy replies")
      ->capture_default_str();
  app.add_option("--max-in-flight-per-client", options.limits.max_in_flight_per_client,
                 "One client's requests queued or with the workers before Busy replies")
      ->capture_default_str();
  app.add_option("--max-queued-replies", options.limits.max_queued_replies,
                 "Unread replies kept per client; beyond, replies are dropped")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-queued-reply-bytes", options.limits.max_queued_reply_bytes,
                 "Bytes of unsent replies kept per client; beyond, replies are dropped")
      ->capture_default_str();
  app.add_option("--max-total-reply-bytes", options.limits.max_total_reply_bytes,
                 "Bytes of unsent replies kept for all clients; beyond, a reply over 64 KiB "
                 "gets Busy")
      ->capture_default_str();
  app.add_option("--max-unread-requests", options.limits.max_unread_requests,
                 "Requests a client may have waiting unread; beyond, its connection is not read")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  app.add_option("--max-connections", options.limits.max_connections,
                 "Open connections; beyond, new ones are closed at the handshake")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app.add_option("--tcp-send-buffer", options.limits.tcp_send_buffer_bytes,
                 "Kernel send buffer per connection (SO_SNDBUF), bytes")
      ->capture_default_str()
      ->check(CLI::Range(4096, 1 << 30));
  app.add_option("--max-unacked-reply-bytes", options.limits.max_unacked_reply_bytes,
                 "Reply bytes a client's kernel may leave unacknowledged; beyond, it is not "
                 "reading and its requests are dropped (0: no check)")
      ->capture_default_str();
  app.add_option(
         "--disconnect-unread-after", options.limits.disconnect_unread_seconds,
         "Seconds a client with a CURVE key (or a plain one from another machine or on ipc://) may "
         "leave its replies unread before it is disconnected and its key (its address) "
         "refused for --ban-seconds (0: never)")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  app.add_option("--ban-seconds", options.limits.ban_seconds,
                 "How long the key (or address) of a client disconnected for not reading is "
                 "refused (at least 1 s: a shorter ban lets it straight back in)")
      ->check(CLI::Range(1.0, 86400.0 * 30))
      ->capture_default_str();
  app.add_option("--front-end-cpu", options.front_end_cpu,
                 "Run the main loop and ZeroMQ's I/O thread on this CPU (the workers on any): "
                 "their hand-offs then never wake another core")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--curve-server-key", options.curve_server_key,
                 "CURVE key-pair file of the daemon (posetree keygen): encrypts and "
                 "authenticates; required for a bind beyond loopback unless --insecure");
  app.add_option("--authorized-keys", options.authorized_keys,
                 "Client public keys allowed to connect, one a line (reloaded on SIGHUP)");
  app.add_flag(
      "--insecure", options.insecure,
      "Allow a bind beyond loopback without CURVE: anyone who reaches it reads the library");
  app.add_option("--replica-of", options.replica_of,
                 "Serve as a replica behind posetree-broker: connect to its back end (this "
                 "endpoint) instead of binding; the broker holds the clients' front end")
      ->excludes(bind)
      ->excludes("--curve-server-key")
      ->excludes("--authorized-keys");
  app.add_option("--broker-public", options.broker_public,
                 "Replica: the broker's CURVE public-key file (a broker with --replica-keys)")
      ->needs("--replica-of");
  app.add_option("--replica-key", options.replica_key,
                 "Replica: this replica's CURVE key-pair file (posetree keygen), listed in the "
                 "broker's --replica-keys")
      ->needs("--replica-of");
  app.add_option("--heartbeat-ms", options.heartbeat_ms,
                 "Replica: heartbeat period to and from the broker (give the broker the same)")
      ->capture_default_str()
      ->check(CLI::Range(10, 10000));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  return posetree::daemon::run_server(options);
}
