// The workers and the queue in front of them. Work goes only to a worker that said it is idle (a
// ROUTER back end, not round-robin), so one long request never holds up another that an idle
// worker could take, and handing work over never blocks the front end.
#pragma once

#include <chrono>
#include <deque>
#include <string>
#include <thread>
#include <vector>

#include <zmq.hpp>

#include "server_state.h"

namespace posetree::daemon {

class WorkerPool {
 public:
  using Clock = std::chrono::steady_clock;
  // One request for the workers: its envelope and payload frames, when it came and when its
  // client stops waiting (Clock::time_point::max() when never).
  struct Job {
    std::vector<zmq::message_t> frames;
    Clock::time_point arrival;
    Clock::time_point deadline;
  };

  // Binds the back end in `context` and starts `threads` workers on it.
  WorkerPool(zmq::context_t& context, Shared& shared, int threads);
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  zmq::socket_t& backend() { return backend_; }
  // No request running or queued.
  bool idle() const { return running_ == 0 && queue_.empty(); }
  // A worker is waiting for work (a job submitted now starts at once).
  bool has_idle_worker() const { return !idle_.empty(); }
  // Starts `job` on an idle worker, or queues it; false (the job untouched) when the queue is full.
  bool submit(Job& job, std::size_t max_queued);
  // Reads one message from a worker: false for a worker saying it is ready, true for a reply
  // (its envelope and response into `reply`). Either way, queued jobs then start on idle
  // workers; those whose deadline has passed go to `expired` instead.
  bool receive(std::vector<zmq::message_t>& reply, std::vector<Job>& expired);
  // Closes the back end and waits for the workers (call after the context's shutdown()).
  void join();

 private:
  void start(Job& job);
  void start_queued(std::vector<Job>& expired);

  Shared& shared_;
  zmq::socket_t backend_;
  std::vector<std::thread> threads_;
  std::vector<std::string> idle_;  // routing ids of workers waiting for work
  std::deque<Job> queue_;
  int running_ = 0;
};

}  // namespace posetree::daemon
