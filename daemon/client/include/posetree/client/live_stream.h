// A live take streamed to posetreed as a stage sends it: frames go in as they arrive, and the
// nearest motions of the latest window come back every frame or every N frames. The window lives
// here, in the client: the daemon stays without per-stream state (README: "Live streams").
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "posetree/client/client.h"

namespace posetree::client {

struct StreamOptions {
  double rate = 120;      // frames per second the stream delivers
  int every = 1;          // ask for the latest window's matches every this many frames
  KnnOptions knn;         // k, gap, scope, filter of each ask
  int timeout_ms = 1000;  // a reply later than this is given up (the connection replaced)
  // Asks outstanding at once. A due frame is sent while fewer are, so a reply late by up to this
  // many asks (a daemon or client descheduled for a few frame periods) costs no frame; beyond
  // it one more waits, and a newer due frame replaces it (dropped). Each holds a window's request.
  int max_in_flight = 4;
  double stall_seconds = 0.5;  // a gap between frames longer than this starts the window afresh
  // The first ask after a (re)start waits until the window holds this share of its frames: a
  // shorter one is mostly a standing pose, which matches other takes' standing poses.
  double warm_share = 0.5;
  // Set: each frame is this skeleton's own joints (joints x 3 floats, global positions), which
  // the daemon maps to the 16 joints as the importer does; empty: each frame is 16 x 3, Y up.
  SourceSkeleton skeleton;
};

// One answer: the stream frame whose arrival asked (its window ends there), and the matches.
struct StreamMatch {
  std::uint64_t frame = 0;
  double latency_ms = 0;                       // from that frame's push to the reply's arrival
  const protocol::KnnResponse* knn = nullptr;  // valid during the callback
};

struct StreamCounters {
  std::uint64_t frames = 0;    // pushed
  std::uint64_t asked = 0;     // frames whose window was sent
  std::uint64_t answered = 0;  // of those, answered Ok
  std::uint64_t dropped = 0;   // due frames never sent: a newer frame replaced them while waiting
  std::uint64_t failed = 0;    // asked but answered with an error, or not within the timeout
  std::uint64_t stalls = 0;    // windows started afresh after a gap
  std::uint64_t warming = 0;   // frames before a (re)started window was warm enough to ask
};

class LiveStream {
 public:
  // `window_frames` and `index_fps` as the daemon's Info gives them (the encoder's window at the
  // index's rate); the stream keeps that many seconds of frames.
  LiveStream(Client& client, const StreamOptions& options, int window_frames, double index_fps);

  // A frame of 16 x 3 joint positions (Y up), or of the skeleton's joints, as it arrives. When one
  // is due, its window (the last window_frames frames at the index's rate, or all since the
  // (re)start while fewer) is sent at once if fewer than max_in_flight asks await replies, or
  // else waits, replacing (dropping) an older one waiting.
  void push(const float* positions);
  // Waits at most `wait_ms` for a reply to an awaited ask and reports it to `on_match` (errors
  // too: the callback's knn is then null and `error` says why); sends the waiting window after
  // it. With several asks outstanding their answers may come out of frame order.
  void poll(int wait_ms,
            const std::function<void(const StreamMatch&, const std::string& error)>& on_match);
  bool awaiting() const { return !in_flight_.empty(); }
  std::size_t in_flight() const { return in_flight_.size(); }
  const StreamCounters& counters() const { return counters_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct Ask {
    std::uint64_t id = 0, frame = 0;
    Clock::time_point pushed, sent;
  };
  void send(std::uint64_t frame, Clock::time_point pushed);
  // The awaited ask `reply` answers: by its id, else (a reply to unreadable bytes, id 0) the
  // oldest; nullptr when it answers none of them.
  const Ask* ask_of(const Reply& reply) const;

  Client& client_;
  StreamOptions options_;
  int step_ = 0;    // frames of the stream per frame of the index (0: sent at the stream's rate)
  int window_ = 0;  // frames each ask sends
  std::size_t frame_floats_ = 0;  // floats a frame: 48, or 3 per joint of the skeleton
  std::size_t span_ = 0;          // frames of the stream a window covers
  std::uint64_t warm_ = 0;        // frames since a (re)start before the first ask
  std::vector<float> ring_;       // the last span_ frames, frame_floats_ each
  std::vector<float> window_floats_;
  std::uint64_t pushed_ = 0, since_ = 0;  // frames pushed; the first since the last stall
  Clock::time_point last_push_;
  std::vector<Ask> in_flight_;  // in the order sent; capacity max_in_flight, reserved once
  bool waiting_ = false;
  std::uint64_t waiting_frame_ = 0;
  Clock::time_point waiting_pushed_;
  StreamCounters counters_;
};

}  // namespace posetree::client
