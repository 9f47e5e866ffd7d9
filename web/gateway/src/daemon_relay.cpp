#include "daemon_relay.h"

#include <thread>

#include "error_reply.h"
#include "posetree/client/client.h"

namespace posetree::web {

namespace {

GatewayLimits limits_of(const client::Reply& reply) {
  const auto* info = reply.body<protocol::InfoResponse>();
  if (!reply.ok() || info == nullptr || info->limits_json() == nullptr) return {};
  try {
    return parse_limits_json(info->limits_json()->str());
  } catch (const std::exception&) {
    return {};
  }
}

}  // namespace

DaemonRelay::DaemonRelay(std::string endpoint, int timeout_ms, SharedLimits& limits,
                         std::function<void(Frame)> on_reply)
    : state_(std::make_shared<State>()) {
  std::thread(run, state_, std::move(endpoint), timeout_ms, &limits, std::move(on_reply)).detach();
}

DaemonRelay::~DaemonRelay() {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stopping = true;
  }
  state_->wake.notify_one();
}

void DaemonRelay::submit(std::uint64_t id, Frame frame) {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->queue.emplace_back(id, std::move(frame));
  }
  state_->wake.notify_one();
}

void DaemonRelay::run(std::shared_ptr<State> state, std::string endpoint, int timeout_ms,
                      SharedLimits* limits, std::function<void(Frame)> on_reply) {
  // The client lives on this thread only, as posetree_client asks (one Client per thread).
  client::Client client(endpoint, timeout_ms);
  for (;;) {
    std::pair<std::uint64_t, Frame> item;
    {
      std::unique_lock<std::mutex> lock(state->mutex);
      state->wake.wait(lock, [&] { return state->stopping || !state->queue.empty(); });
      if (state->stopping) return;
      item = std::move(state->queue.front());
      state->queue.pop_front();
    }
    // A daemon that was down when the gateway started tells its limits once it answers.
    if (!limits->get().from_daemon) {
      const GatewayLimits fetched = limits_of(client.info());
      if (fetched.from_daemon) limits->set(fetched);
    }
    const client::Reply reply = client.send_raw(item.second.data(), item.second.size(), item.first);
    if (reply.response() != nullptr)
      on_reply(reply.bytes());
    else
      on_reply(error_reply(item.first, protocol::StatusCode::Internal,
                           "gateway: " + reply.error() + " (daemon " + endpoint + ")"));
  }
}

GatewayLimits fetch_limits(const std::string& endpoint, int timeout_ms) {
  client::Client client(endpoint, timeout_ms);
  return limits_of(client.info());
}

}  // namespace posetree::web
