#include "posetree/daemon/server.h"

#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <zmq.hpp>

#include "posetree/core/atomic_file.h"
#include "posetree/daemon/query_handler.h"
#include "posetree/daemon/request_stats.h"
#include "posetree/daemon/served_index.h"

namespace posetree::daemon {
namespace {

constexpr const char* kBackend = "inproc://posetree-workers";
constexpr std::size_t kMaxFrames = 16;  // envelope frames plus the request

// What the workers share: the index now served (swapped whole on reload) and the counters.
struct Shared {
  std::shared_ptr<const ServedIndex> index;
  RequestStats stats;
  Limits limits;
};

// Receives every frame of one message into `frames`; returns how many were kept (extra frames
// of an absurd message are drained and dropped).
std::size_t receive_message(zmq::socket_t& socket, std::array<zmq::message_t, kMaxFrames>& frames) {
  std::size_t count = 0;
  bool more = true;
  while (more) {
    zmq::message_t& target = count < kMaxFrames ? frames[count] : frames[kMaxFrames - 1];
    if (!socket.recv(target, zmq::recv_flags::none)) return 0;
    more = target.more();
    if (count < kMaxFrames) ++count;
  }
  return count;
}

// Answers the message in frames[0, count): the reply carries back whatever envelope came in, so
// REQ and DEALER clients both work.
void answer(zmq::socket_t& socket, std::array<zmq::message_t, kMaxFrames>& frames,
            std::size_t count, Shared& shared, Workspace& ws) {
  const auto started = std::chrono::steady_clock::now();
  const std::shared_ptr<const ServedIndex> index = std::atomic_load(&shared.index);
  const zmq::message_t& request = frames[count - 1];
  const HandledRequest handled =
      handle_request(*index, request.data(), request.size(), shared.limits, shared.stats, ws);
  for (std::size_t f = 0; f + 1 < count; ++f) socket.send(frames[f], zmq::send_flags::sndmore);
  socket.send(zmq::const_buffer(handled.data, handled.size), zmq::send_flags::none);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  shared.stats.record(handled.type, handled.status == protocol::StatusCode::Ok, seconds);
  if (handled.status != protocol::StatusCode::Ok)
    spdlog::debug("request type {} failed: {}", handled.type, ws.message);
}

// Answers one message waiting on `socket` (a worker's DEALER).
void serve_one(zmq::socket_t& socket, std::array<zmq::message_t, kMaxFrames>& frames,
               Shared& shared, Workspace& ws) {
  const std::size_t count = receive_message(socket, frames);
  if (count >= 2) answer(socket, frames, count, shared, ws);  // else not routed through a ROUTER
}

// The front end's share of the work. Requests that take microseconds are answered on the spot,
// two socket hops shorter. A KNN request is too while the pool is idle and nothing else waits
// (one client's KNN then costs no hand-over); otherwise it goes to the pool, and so do
// Recluster and long lists always, so that the front end keeps answering the rest.
// `in_flight` counts the requests handed to the pool and not yet answered.
void take_request(zmq::socket_t& frontend, zmq::socket_t& backend, bool pool, int& in_flight,
                  std::array<zmq::message_t, kMaxFrames>& frames, Shared& shared, Workspace& ws) {
  const std::size_t count = receive_message(frontend, frames);
  if (count < 2) return;
  const zmq::message_t& request = frames[count - 1];
  const RequestCost cost = request_cost(request.data(), request.size(), shared.limits);
  const bool others_wait = (frontend.get(zmq::sockopt::events) & ZMQ_POLLIN) != 0;
  const bool here = !pool || cost == RequestCost::kMicroseconds ||
                    (cost == RequestCost::kMilliseconds && in_flight == 0 && !others_wait);
  if (here) {
    answer(frontend, frames, count, shared, ws);
    return;
  }
  for (std::size_t f = 0; f < count; ++f)
    backend.send(frames[f], f + 1 < count ? zmq::send_flags::sndmore : zmq::send_flags::none);
  ++in_flight;
}

void worker(zmq::context_t& context, Shared& shared) {
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::linger, 0);
  socket.connect(kBackend);
  Workspace ws;
  std::array<zmq::message_t, kMaxFrames> frames;
  try {
    for (;;) serve_one(socket, frames, shared, ws);
  } catch (const zmq::error_t& e) {
    if (e.num() != ETERM) spdlog::error("worker stopped: {}", e.what());
  }
}

// Moves one whole message from `from` to `to`; false when none was waiting.
bool forward(zmq::socket_t& from, zmq::socket_t& to) {
  zmq::message_t frame;
  bool more = true;
  bool moved = false;
  while (more) {
    if (!from.recv(frame, zmq::recv_flags::dontwait)) return moved;
    more = frame.more();
    to.send(frame, more ? zmq::send_flags::sndmore : zmq::send_flags::none);
    moved = true;
  }
  return moved;
}

void reload(const std::string& path, Shared& shared) {
  Result<std::shared_ptr<const ServedIndex>> next = ServedIndex::load(path);
  if (!next) {
    spdlog::error("reload refused, still serving the previous index: {}", next.error().message);
    return;
  }
  std::atomic_store(&shared.index, std::shared_ptr<const ServedIndex>(next.value()));
  shared.stats.record_reload();
  spdlog::info("reloaded {}: {} frames, {} exemplars, {} clips", path, next.value()->frame_count(),
               next.value()->exemplar_count(), next.value()->clip_count());
}

}  // namespace

int run_server(const ServerOptions& options) {
  // Signals arrive through a descriptor the main loop polls, so no thread is interrupted.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);  // before any thread starts: they inherit it
  const int signal_fd = signalfd(-1, &signals, SFD_CLOEXEC);
  if (signal_fd < 0) {
    spdlog::error("signalfd failed");
    return 1;
  }

  Shared shared;
  shared.limits = options.limits;
  Result<std::shared_ptr<const ServedIndex>> loaded = ServedIndex::load(options.index_path);
  if (!loaded) {
    spdlog::error("{}", loaded.error().message);
    close(signal_fd);
    return 1;
  }
  shared.index = loaded.value();
  spdlog::info("mapped {}: {} frames, {} exemplars, {} clips, build {}", options.index_path,
               shared.index->frame_count(), shared.index->exemplar_count(),
               shared.index->clip_count(), shared.index->build_id());

  zmq::context_t context(1);
  zmq::socket_t frontend(context, zmq::socket_type::router);
  zmq::socket_t backend(context, zmq::socket_type::dealer);
  std::string endpoint;
  try {
    frontend.set(zmq::sockopt::linger, 0);
    // Beyond 4x the request limit a peer is dropped unread; below it, it gets an error reply.
    frontend.set(zmq::sockopt::maxmsgsize,
                 static_cast<std::int64_t>(4 * options.limits.max_message_bytes));
    frontend.bind(options.bind);
    endpoint = frontend.get(zmq::sockopt::last_endpoint);
    backend.set(zmq::sockopt::linger, 0);
    backend.bind(kBackend);
  } catch (const zmq::error_t& e) {
    spdlog::error("cannot bind {}: {}", options.bind, e.what());
    close(signal_fd);
    return 1;
  }

  // One thread: the main loop answers requests itself, two socket hops shorter per request.
  const bool direct = options.threads == 1;
  std::vector<std::thread> workers;
  for (int t = 0; t < options.threads && !direct; ++t)
    workers.emplace_back([&context, &shared] { worker(context, shared); });
  spdlog::info("serving on {} with {} {}", endpoint, options.threads,
               direct ? "thread (no worker pool)" : "workers");
  if (!options.ready_file.empty()) {
    if (const Status written = write_file_atomically(options.ready_file, endpoint + "\n"); !written)
      spdlog::error("{}", written.error().message);
  }

  std::array<zmq::pollitem_t, 3> items = {{{frontend.handle(), 0, ZMQ_POLLIN, 0},
                                           {backend.handle(), 0, ZMQ_POLLIN, 0},
                                           {nullptr, signal_fd, ZMQ_POLLIN, 0}}};
  int in_flight = 0;  // requests handed to the pool, not yet answered
  Workspace front_ws;
  std::array<zmq::message_t, kMaxFrames> front_frames;
  bool running = true;
  while (running) {
    try {
      zmq::poll(items.data(), items.size(), std::chrono::milliseconds(-1));
    } catch (const zmq::error_t& e) {
      if (e.num() == EINTR) continue;
      spdlog::error("poll failed: {}", e.what());
      break;
    }
    if (items[0].revents & ZMQ_POLLIN) {
      try {
        take_request(frontend, backend, !direct, in_flight, front_frames, shared, front_ws);
      } catch (const zmq::error_t& e) {
        spdlog::error("serving failed: {}", e.what());
      }
    }
    if ((items[1].revents & ZMQ_POLLIN) && forward(backend, frontend)) --in_flight;
    if (items[2].revents & ZMQ_POLLIN) {
      signalfd_siginfo info{};
      if (read(signal_fd, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) continue;
      if (info.ssi_signo == SIGHUP) {
        spdlog::info("SIGHUP: reloading {}", options.index_path);
        reload(options.index_path, shared);
      } else {
        spdlog::info("signal {}: stopping", info.ssi_signo);
        running = false;
      }
    }
  }
  frontend.close();
  backend.close();
  context.shutdown();  // workers blocked in recv get ETERM
  for (std::thread& w : workers) w.join();
  close(signal_fd);
  spdlog::info("stopped");
  return 0;
}

}  // namespace posetree::daemon
