// One lane of a browser session to posetreed: a thread with its own client connection that
// forwards checked frames one at a time and hands each reply (or the gateway's error) back.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "gateway_limits.h"

namespace posetree::web {

using Frame = std::vector<std::uint8_t>;

class DaemonRelay {
 public:
  // `on_reply` runs on the relay's thread with every reply, in request order; it may outlive the
  // session, so it must hold the session weakly.
  DaemonRelay(std::string endpoint, int timeout_ms, SharedLimits& limits,
              std::function<void(Frame)> on_reply);
  // Stops without waiting: a request the daemon is answering finishes on the detached thread and
  // its reply is dropped; frames still queued are never sent.
  ~DaemonRelay();
  DaemonRelay(const DaemonRelay&) = delete;
  DaemonRelay& operator=(const DaemonRelay&) = delete;

  void submit(std::uint64_t id, Frame frame);

 private:
  struct State {
    std::mutex mutex;
    std::condition_variable wake;
    std::deque<std::pair<std::uint64_t, Frame>> queue;
    bool stopping = false;
  };
  static void run(std::shared_ptr<State> state, std::string endpoint, int timeout_ms,
                  SharedLimits* limits, std::function<void(Frame)> on_reply);

  std::shared_ptr<State> state_;
};

// The daemon's limits from its Info reply; the defaults (from_daemon false) when none comes.
GatewayLimits fetch_limits(const std::string& endpoint, int timeout_ms);

}  // namespace posetree::web
