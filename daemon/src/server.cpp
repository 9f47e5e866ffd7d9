#include "posetree/daemon/server.h"

#include <signal.h>
#include <sys/eventfd.h>
#include <sys/resource.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <zmq.hpp>

#include "connection_monitor.h"
#include "front_end.h"
#include "front_end_security.h"
#include "index_lease.h"
#include "index_reloader.h"
#include "posetree/core/atomic_file.h"
#include "replica_link.h"
#include "server_state.h"
#include "worker_pool.h"
#include "zap_handler.h"

namespace posetree::daemon {
namespace {

using Clock = std::chrono::steady_clock;

// SIGHUP: the authorized keys are read again; a file that does not read keeps the previous ones.
void reload_keys(const std::string& path, FrontEnd& front, ZapHandler& zap) {
  if (path.empty()) return;
  Result<std::shared_ptr<const KeySet>> keys = read_key_set(path);
  if (!keys) {
    spdlog::error("{}; keeping the previous authorized keys", keys.error().message);
    return;
  }
  zap.authorize(keys.value());
  front.keys = keys.value();
  spdlog::info("authorized keys: {} from {}", front.keys->size(), path);
}

// Each connection holds a descriptor: let the daemon open as many as the hard limit allows.
void raise_descriptor_limit(std::uint32_t max_connections) {
  rlimit limit{};
  if (getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  limit.rlim_cur = limit.rlim_max;
  if (setrlimit(RLIMIT_NOFILE, &limit) != 0 || getrlimit(RLIMIT_NOFILE, &limit) != 0) return;
  if (limit.rlim_cur < max_connections + 64u)
    spdlog::warn("--max-connections {}: only {} file descriptors allowed (ulimit -n)",
                 max_connections, limit.rlim_cur);
}

// Sets the front end's options: bounds on messages and queues, ZAP for every handshake, CURVE.
void configure_front_end(zmq::socket_t& frontend, const Limits& limits,
                         const client::CurveKeyFile& keys, bool router) {
  frontend.set(zmq::sockopt::linger, 0);
  // Beyond 4x the request limit a peer is dropped unread; below it, it gets an error reply.
  frontend.set(zmq::sockopt::maxmsgsize, static_cast<std::int64_t>(4 * limits.max_message_bytes));
  // Unread replies queue up to this many per client; then a send fails instead of growing.
  frontend.set(zmq::sockopt::sndhwm, static_cast<int>(limits.max_queued_replies));
  // A client's requests wait unread up to this many; then ZeroMQ stops reading its connection.
  frontend.set(zmq::sockopt::rcvhwm, static_cast<int>(limits.max_unread_requests));
  frontend.set(zmq::sockopt::sndbuf, static_cast<int>(limits.tcp_send_buffer_bytes));
  if (router) frontend.set(zmq::sockopt::router_mandatory, 1);
  // With a domain set, ZeroMQ asks the ZAP handler about plain connections too (the cap).
  frontend.set(zmq::sockopt::zap_domain, kZapDomain);
  if (!keys.secret_key.empty()) {
    frontend.set(zmq::sockopt::curve_server, 1);
    frontend.set(zmq::sockopt::curve_secretkey, keys.secret_key);
  }
}

// The front end on one CPU: ZeroMQ's I/O thread (set before the context starts it) and the
// calling thread, the main loop (after the workers have started, so that they keep every CPU).
bool check_cpu(int cpu) {
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  if (cpu < cpus) return true;
  spdlog::error("--front-end-cpu {}: this machine has CPUs 0 to {}", cpu, cpus - 1);
  return false;
}

void pin_this_thread(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  if (pthread_setaffinity_np(pthread_self(), sizeof set, &set) != 0)
    spdlog::warn("--front-end-cpu {}: the main loop could not be pinned", cpu);
}

}  // namespace

int run_server(const ServerOptions& options) {
  // Signals arrive through a descriptor the main loop polls, so no thread is interrupted.
  sigset_t signals;
  sigemptyset(&signals);
  for (const int s : {SIGINT, SIGTERM, SIGHUP, kLeaseBreakSignal}) sigaddset(&signals, s);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before any thread starts: they inherit it
  const int signal_fd = signalfd(-1, &signals, SFD_CLOEXEC);
  const int reload_fd = eventfd(0, EFD_CLOEXEC);
  if (signal_fd < 0 || reload_fd < 0) {
    spdlog::error("signalfd or eventfd failed");
    return 1;
  }

  const Result<client::CurveKeyFile> keys = front_end_keys(options);
  Result<std::shared_ptr<const KeySet>> authorized = read_key_set(options.authorized_keys);
  const Result<ReplicaSettings> link_settings = replica_settings(options);
  if (!keys || !authorized || !link_settings) {
    spdlog::error("{}", !keys         ? keys.error().message
                        : !authorized ? authorized.error().message
                                      : link_settings.error().message);
    close(signal_fd);
    close(reload_fd);
    return 2;
  }
  raise_descriptor_limit(options.limits.max_connections);

  Shared shared;
  shared.limits = options.limits;
  Result<std::shared_ptr<const ServedIndex>> loaded = ServedIndex::load(options.index_path);
  if (!loaded) {
    spdlog::error("{}", loaded.error().message);
    close(signal_fd);
    close(reload_fd);
    return 1;
  }
  swap_in(shared, std::move(loaded.value()));  // no other owner: a lease break can release it
  spdlog::info("mapped {}: {} frames, {} exemplars, {} clips, build {}", options.index_path,
               shared.index->frame_count(), shared.index->exemplar_count(),
               shared.index->clip_count(), shared.index->build_id());

  zmq::context_t context(1);
  if (options.front_end_cpu >= 0) {
    if (!check_cpu(options.front_end_cpu)) {
      close(signal_fd);
      close(reload_fd);
      return 2;
    }
    context.set(zmq::ctxopt::thread_affinity_cpu_add, options.front_end_cpu);
  }
  // Both answer before the front end binds: no handshake goes unchecked or uncounted.
  ZapHandler zap(context, shared.stats, options.limits.max_connections);
  zap.authorize(authorized.value());
  // A replica's front end is a DEALER connected to the broker, which holds the clients' ROUTER.
  const bool replica = !options.replica_of.empty();
  zmq::socket_t frontend(context, replica ? zmq::socket_type::dealer : zmq::socket_type::router);
  ConnectionMonitor monitor(context, frontend, shared.stats);
  std::string endpoint;
  std::unique_ptr<ReplicaLink> link;
  try {
    configure_front_end(frontend, options.limits, keys.value(), !replica);
    if (replica) {
      link = std::make_unique<ReplicaLink>(frontend, shared, link_settings.value());
      endpoint = options.replica_of;
    } else {
      frontend.bind(options.bind);
      endpoint = frontend.get(zmq::sockopt::last_endpoint);
    }
  } catch (const zmq::error_t& e) {
    spdlog::error("cannot bind {}: {}", options.bind, e.what());
    frontend.close();
    context.shutdown();  // the ZAP handler's and the monitor's threads end
    close(signal_fd);
    close(reload_fd);
    return 1;
  }

  // The main loop answers what takes microseconds; the workers (at least one, so a long request
  // never delays a signal) take the rest.
  WorkerPool pool(context, shared, options.threads);
  if (options.front_end_cpu >= 0) pin_this_thread(options.front_end_cpu);
  spdlog::info("{} {} with {} workers{}", replica ? "replica of the broker at" : "serving on",
               endpoint, options.threads,
               keys.value().secret_key.empty() ? ""
               : authorized.value() ? ", CURVE with " + std::to_string(authorized.value()->size()) +
                                          " authorized keys"
                                    : ", CURVE (any client key)");
  if (!options.ready_file.empty() && !replica) {  // a replica's once the broker accepts it
    if (const Status written = write_file_atomically(options.ready_file, endpoint + "\n"); !written)
      spdlog::error("{}", written.error().message);
  }

  std::array<zmq::pollitem_t, 4> items = {{{frontend.handle(), 0, ZMQ_POLLIN, 0},
                                           {pool.backend().handle(), 0, ZMQ_POLLIN, 0},
                                           {nullptr, signal_fd, ZMQ_POLLIN, 0},
                                           {nullptr, reload_fd, ZMQ_POLLIN, 0}}};
  FrontEnd front{frontend,
                 pool,
                 shared,
                 ReplyBudget(options.limits.max_queued_reply_bytes,
                             options.limits.max_total_reply_bytes, shared.stats.queued_reply_bytes),
                 authorized.value(),
                 {},
                 {},
                 {},
                 link.get()};
  front.zap = &zap;
  Reloader reloader(reload_fd);
  bool reload_again = false;  // a SIGHUP came while a reload was running
  auto last_sweep = Clock::now();
  bool running = true;
  while (running) {
    try {
      zmq::poll(items.data(), items.size(),
                link ? link->wait(Clock::now()) : std::chrono::milliseconds(1000));
      if (items[0].revents & ZMQ_POLLIN) take_requests(front);
      if (items[1].revents & ZMQ_POLLIN) take_worker_message(front);
      if (link) link->tick(Clock::now());
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      spdlog::error("serving failed: {}", e.what());
    }
    if (items[3].revents & ZMQ_POLLIN) {
      finish_reload(options.index_path, shared, reloader);
      if (reload_again) {
        reload_again = false;
        reloader.start(options.index_path);
      }
    }
    if (items[2].revents & ZMQ_POLLIN) {
      signalfd_siginfo info{};
      if (read(signal_fd, &info, sizeof info) == static_cast<ssize_t>(sizeof info)) {
        if (info.ssi_signo == static_cast<std::uint32_t>(kLeaseBreakSignal)) {
          detach_from_file(shared, info.ssi_fd);
        } else if (info.ssi_signo == SIGHUP) {
          spdlog::info("SIGHUP: reloading {}", options.index_path);
          reload_keys(options.authorized_keys, front, zap);
          if (reloader.busy())
            reload_again = true;
          else
            reloader.start(options.index_path);
        } else {
          spdlog::info("signal {}: stopping", info.ssi_signo);
          running = false;
        }
      }
    }
    if (const auto now = Clock::now(); now - last_sweep > std::chrono::seconds(10)) {
      front.peers.sweep(now);
      last_sweep = now;
    }
  }
  shared.stopping = true;  // a Recluster in progress gives up at its next iteration
  frontend.close();
  context.shutdown();  // workers, the ZAP handler and the monitor blocked in recv get ETERM
  pool.join();
  zap.join();
  monitor.join();
  close(signal_fd);
  close(reload_fd);
  spdlog::info("stopped");
  return 0;
}

}  // namespace posetree::daemon
