#include "posetree/client/live_stream.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace posetree::client {
LiveStream::LiveStream(Client& client, const StreamOptions& options, int window_frames,
                       double index_fps)
    : client_(client), options_(options) {
  options_.every = std::max(options_.every, 1);
  options_.max_in_flight = std::max(options_.max_in_flight, 1);
  in_flight_.reserve(static_cast<std::size_t>(options_.max_in_flight));
  const double ratio = options_.rate / index_fps;
  // A whole multiple of the index's rate: every step-th frame is exactly what the daemon's
  // resampling would take, at a step-th of the bytes. Any other rate goes as it is.
  if (std::abs(ratio - std::round(ratio)) < 1e-6 && std::round(ratio) >= 1) {
    step_ = static_cast<int>(std::round(ratio));
    window_ = window_frames;
  } else {
    step_ = 0;
    window_ = static_cast<int>(std::lround((window_frames - 1) * ratio)) + 1;
  }
  span_ = step_ > 0 ? static_cast<std::size_t>((window_frames - 1) * step_ + 1)
                    : static_cast<std::size_t>(window_);
  const int warm_window =
      static_cast<int>(std::ceil(std::clamp(options_.warm_share, 0.0, 1.0) * (window_ - 1))) + 1;
  warm_ =
      static_cast<std::uint64_t>(warm_window - 1) * static_cast<std::uint64_t>(std::max(step_, 1));
  frame_floats_ = options_.skeleton.empty() ? 48 : 3 * options_.skeleton.joint_names.size();
  ring_.assign(span_ * frame_floats_, 0.0f);
  window_floats_.assign(static_cast<std::size_t>(window_) * frame_floats_, 0.0f);
}

void LiveStream::push(const float* positions) {
  const Clock::time_point now = Clock::now();
  if (pushed_ > since_ &&
      std::chrono::duration<double>(now - last_push_).count() > options_.stall_seconds) {
    since_ = pushed_;  // the motion before the gap is not this window's
    ++counters_.stalls;
  }
  last_push_ = now;
  const std::uint64_t frame = pushed_++;
  std::memcpy(&ring_[(frame % span_) * frame_floats_], positions, frame_floats_ * sizeof(float));
  ++counters_.frames;
  if (frame - since_ < warm_) {
    ++counters_.warming;
    return;
  }
  if ((frame - since_ - warm_) % static_cast<std::uint64_t>(options_.every) != 0) return;
  if (in_flight_.size() < static_cast<std::size_t>(options_.max_in_flight)) {
    send(frame, now);
    return;
  }
  if (waiting_) ++counters_.dropped;  // a newer window replaces the one not yet sent
  waiting_ = true;
  waiting_frame_ = frame;
  waiting_pushed_ = now;
}

void LiveStream::send(std::uint64_t frame, Clock::time_point pushed) {
  // The window ending at `frame`, no further back than the stream's (re)start: the frames
  // before it are other motion (the daemon codes the centre of what it is sent).
  const std::uint64_t stride = step_ > 0 ? static_cast<std::uint64_t>(step_) : 1;
  const int count = static_cast<int>(
      std::min<std::uint64_t>(static_cast<std::uint64_t>(window_), (frame - since_) / stride + 1));
  for (int i = 0; i < count; ++i) {
    const std::uint64_t at = frame - static_cast<std::uint64_t>(count - 1 - i) * stride;
    std::memcpy(&window_floats_[static_cast<std::size_t>(i) * frame_floats_],
                &ring_[(at % span_) * frame_floats_], frame_floats_ * sizeof(float));
  }
  const double fps = step_ > 0 ? options_.rate / step_ : options_.rate;
  ++counters_.asked;
  Ask ask;
  ask.id = client_.send_knn_window(window_floats_.data(),
                                   static_cast<std::size_t>(count) * frame_floats_,
                                   static_cast<float>(fps), options_.knn, options_.skeleton);
  ask.frame = frame;
  ask.pushed = pushed;
  ask.sent = Clock::now();
  if (ask.id == 0)
    ++counters_.failed;
  else
    in_flight_.push_back(ask);
}

const LiveStream::Ask* LiveStream::ask_of(const Reply& reply) const {
  const std::uint64_t id = reply.response() != nullptr ? reply.response()->id() : 0;
  if (id == 0) return &in_flight_.front();
  for (const Ask& ask : in_flight_)
    if (ask.id == id) return &ask;
  return nullptr;
}

void LiveStream::poll(
    int wait_ms,
    const std::function<void(const StreamMatch&, const std::string& error)>& on_match) {
  if (!awaiting()) return;
  // The oldest ask's timeout bounds the wait.
  const auto waited =
      std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - in_flight_.front().sent);
  const int left = options_.timeout_ms - static_cast<int>(waited.count());
  std::optional<Reply> reply =
      client_.take_reply(Client::kAnyReply, std::clamp(wait_ms, 0, std::max(left, 0)));
  if (reply) {
    const Ask* ask = ask_of(*reply);
    if (ask == nullptr) return;  // answers no awaited ask
    StreamMatch match;
    match.frame = ask->frame;
    match.latency_ms =
        std::chrono::duration<double, std::milli>(Clock::now() - ask->pushed).count();
    in_flight_.erase(in_flight_.begin() + (ask - in_flight_.data()));
    if (reply->ok()) {
      ++counters_.answered;
      match.knn = reply->body<protocol::KnnResponse>();
      on_match(match, std::string());
    } else {
      ++counters_.failed;
      on_match(match, reply->error());
    }
  } else if (left > wait_ms) {
    return;  // not yet
  } else {
    client_.abandon();  // the replies, if they ever come, go to the old connection
    const std::string error = "no reply within " + std::to_string(options_.timeout_ms) + " ms";
    for (const Ask& ask : in_flight_) {
      ++counters_.failed;
      StreamMatch match;
      match.frame = ask.frame;
      on_match(match, error);
    }
    in_flight_.clear();
  }
  if (waiting_) {
    waiting_ = false;
    send(waiting_frame_, waiting_pushed_);
  }
}

}  // namespace posetree::client
