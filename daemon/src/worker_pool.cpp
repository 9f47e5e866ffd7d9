#include "worker_pool.h"

#include <cstdint>
#include <cstring>

#include <spdlog/spdlog.h>

#include "message_frames.h"
#include "posetree/daemon/query_handler.h"

namespace posetree::daemon {
namespace {

constexpr const char* kBackend = "inproc://posetree-workers";

// Travels in front of a job's frames: steady-clock nanoseconds of its arrival and deadline.
struct Stamp {
  std::int64_t arrival_ns = 0;
  std::int64_t deadline_ns = 0;
};

std::int64_t to_ns(WorkerPool::Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

WorkerPool::Clock::time_point from_ns(std::int64_t ns) {
  return WorkerPool::Clock::time_point(
      std::chrono::duration_cast<WorkerPool::Clock::duration>(std::chrono::nanoseconds(ns)));
}

// Answers [stamp, envelope..., request] messages until the context shuts down. Latency counts
// from the request's arrival at the front end, so time spent queued shows in Stats.
void work(zmq::context_t& context, Shared& shared) {
  zmq::socket_t socket(context, zmq::socket_type::dealer);
  socket.set(zmq::sockopt::linger, 0);
  socket.connect(kBackend);
  Workspace ws;
  ws.stopping = &shared.stopping;
  Frames frames;
  try {
    socket.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::none);  // ready
    for (;;) {
      const std::size_t count = receive_message(socket, frames);
      if (count < 3 || frames[0].size() != sizeof(Stamp)) continue;
      Stamp stamp;
      std::memcpy(&stamp, frames[0].data(), sizeof stamp);
      ws.deadline = from_ns(stamp.deadline_ns);
      const std::shared_ptr<const ServedIndex> index = std::atomic_load(&shared.index);
      const zmq::message_t& request = frames[count - 1];
      const HandledRequest handled =
          handle_request(*index, request.data(), request.size(), shared.limits, shared.stats, ws);
      // Counted before the reply leaves, so a Stats request sent after it sees this one.
      const double seconds =
          std::chrono::duration<double>(WorkerPool::Clock::now() - from_ns(stamp.arrival_ns))
              .count();
      shared.stats.record(handled.type, handled.status == protocol::StatusCode::Ok, seconds);
      for (std::size_t f = 1; f + 1 < count; ++f) socket.send(frames[f], zmq::send_flags::sndmore);
      socket.send(zmq::const_buffer(handled.data, handled.size), zmq::send_flags::none);
      if (handled.status != protocol::StatusCode::Ok)
        spdlog::debug("request type {} failed: {}", handled.type, ws.message);
    }
  } catch (const zmq::error_t& e) {
    if (e.num() != ETERM) spdlog::error("worker stopped: {}", e.what());
  }
}

}  // namespace

WorkerPool::WorkerPool(zmq::context_t& context, Shared& shared, int threads)
    : shared_(shared), backend_(context, zmq::socket_type::router) {
  backend_.set(zmq::sockopt::linger, 0);
  backend_.set(zmq::sockopt::router_mandatory, 1);
  backend_.bind(kBackend);
  for (int t = 0; t < threads; ++t)
    threads_.emplace_back([&context, &shared] { work(context, shared); });
}

bool WorkerPool::submit(Job& job, std::size_t max_queued) {
  if (!idle_.empty()) {
    start(job);
    return true;
  }
  if (queue_.size() >= max_queued) return false;
  queue_.push_back(std::move(job));
  return true;
}

void WorkerPool::start(Job& job) {
  const std::string worker = std::move(idle_.back());
  idle_.pop_back();
  const Stamp stamp{to_ns(job.arrival), to_ns(job.deadline)};
  // The worker asked for this job, so its queue is empty: these sends never wait.
  backend_.send(zmq::buffer(worker), zmq::send_flags::sndmore);
  backend_.send(zmq::const_buffer(&stamp, sizeof stamp), zmq::send_flags::sndmore);
  for (std::size_t f = 0; f < job.frames.size(); ++f)
    backend_.send(job.frames[f],
                  f + 1 < job.frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
  ++running_;
}

void WorkerPool::start_queued(std::vector<Job>& expired) {
  const Clock::time_point now = Clock::now();
  while (!idle_.empty() && !queue_.empty()) {
    Job job = std::move(queue_.front());
    queue_.pop_front();
    if (now > job.deadline)
      expired.push_back(std::move(job));  // its client stopped waiting: not worth a worker
    else
      start(job);
  }
}

bool WorkerPool::receive(std::vector<zmq::message_t>& reply, std::vector<Job>& expired) {
  reply.clear();
  zmq::message_t frame;
  std::string worker;
  bool more = true;
  for (bool first = true; more; first = false) {
    if (!backend_.recv(frame, zmq::recv_flags::dontwait)) return false;
    more = frame.more();
    if (first)
      worker = frame.to_string();
    else
      reply.emplace_back(std::move(frame));
  }
  idle_.push_back(std::move(worker));
  const bool answered = reply.size() >= 2;  // a lone empty frame says "ready"
  if (answered) --running_;
  start_queued(expired);
  return answered;
}

void WorkerPool::join() {
  backend_.close();
  for (std::thread& t : threads_) t.join();
}

}  // namespace posetree::daemon
