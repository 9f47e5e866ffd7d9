// Live streams against posetreed: a take of the index streamed frame by frame matches itself (as
// 16-joint frames, or as its skeleton's raw joints, which the daemon maps), asks in flight at once
// each get their own answer, a slow consumer holds max_in_flight asks and one window waiting
// (older ones dropped and counted), and a stall starts the window afresh.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "daemon_process.h"
#include "posetree/client/live_stream.h"
#include "posetree/import/motion_importer.h"
#include "test_support.h"

namespace {

namespace pr = posetree::protocol;
using posetree::client::Client;
using posetree::client::LiveStream;
using posetree::client::StreamMatch;

struct Take {
  std::vector<float> positions;  // frames x 48
  int window_frames = 61;
  double fps = 30;
};

// Clip 2 of the tiny index (01_02, hundreds of frames) as the daemon holds it.
Take take_of(Client& client) {
  Take t;
  const auto info = client.info();
  REQUIRE(info.ok());
  t.window_frames = static_cast<int>(info.body<pr::InfoResponse>()->window_frames());
  t.fps = info.body<pr::InfoResponse>()->fps();
  const auto clip = client.clip(2, 0, 200);
  REQUIRE(clip.ok());
  const auto* p = clip.body<pr::ClipResponse>()->positions();
  t.positions.assign(p->begin(), p->end());
  return t;
}

// A daemon on the tiny index, a client of it, and the take to stream at the index's own rate
// (each window is then 61 consecutive frames).
struct Stage {
  posetree::test::DaemonProcess daemon;
  Client client;
  Take take;
  posetree::client::StreamOptions options;
  explicit Stage(const std::string& name)
      : daemon(POSETREE_DAEMON_TEST_INDEX, posetree::test::make_temp_dir(name) + "/log", 2),
        client(daemon.endpoint()) {
    REQUIRE(daemon.running());
    take = take_of(client);
    options.rate = take.fps;
  }
};

}  // namespace

TEST_CASE("a streamed take of the index matches itself, every window answered") {
  Stage stage("stream");
  const Take& take = stage.take;
  stage.options.every = 5;
  stage.options.knn.k = 3;
  LiveStream stream(stage.client, stage.options, take.window_frames, take.fps);
  int own = 0, answers = 0;
  std::vector<std::uint64_t> frames;
  const auto frame_count = static_cast<int>(take.positions.size() / 48);
  for (int f = 0; f < frame_count; ++f) {
    stream.push(&take.positions[static_cast<std::size_t>(f) * 48]);
    while (stream.awaiting())  // a consumer as fast as the daemon: nothing waits, nothing drops
      stream.poll(1000, [&](const StreamMatch& m, const std::string& error) {
        REQUIRE(error.empty());
        ++answers;
        frames.push_back(m.frame);
        CHECK(m.latency_ms > 0);
        const auto* best = m.knn->matches()->Get(0);
        // The window ends at m.frame (from the take's start while shorter than a window); its
        // code is its centre's.
        const int sent = std::min(take.window_frames, static_cast<int>(m.frame) + 1);
        const int centre = static_cast<int>(m.frame) - (sent - 1) + sent / 2;
        if (best->clip() == 2 && std::abs(static_cast<int>(best->frame()) - centre) <= 3) ++own;
      });
  }
  CHECK(stream.counters().frames == static_cast<std::uint64_t>(frame_count));
  // The first ask waits for half a window (frames 0..30), then every 5th frame asks.
  const int warm = take.window_frames / 2;
  CHECK(stream.counters().warming == static_cast<std::uint64_t>(warm));
  CHECK(stream.counters().asked == static_cast<std::uint64_t>((frame_count - warm + 4) / 5));
  CHECK(stream.counters().answered == stream.counters().asked);
  CHECK(stream.counters().dropped == 0);
  CHECK(frames.front() == static_cast<std::uint64_t>(warm));
  CHECK(frames[1] == static_cast<std::uint64_t>(warm + 5));
  CHECK(own >= answers * 8 / 10);
}

TEST_CASE("asks in flight at once are each answered with their own window's matches") {
  Stage stage("stream-pipelined");
  const Take& take = stage.take;
  stage.options.every = 5;
  stage.options.knn.k = 3;
  stage.options.max_in_flight = 3;
  LiveStream stream(stage.client, stage.options, take.window_frames, take.fps);
  int own = 0, answers = 0;
  std::size_t most_in_flight = 0;
  std::vector<std::uint64_t> frames;
  const auto on_match = [&](const StreamMatch& m, const std::string& error) {
    REQUIRE(error.empty());
    ++answers;
    frames.push_back(m.frame);
    const auto* best = m.knn->matches()->Get(0);
    const int sent = std::min(take.window_frames, static_cast<int>(m.frame) + 1);
    const int centre = static_cast<int>(m.frame) - (sent - 1) + sent / 2;
    if (best->clip() == 2 && std::abs(static_cast<int>(best->frame()) - centre) <= 3) ++own;
  };
  const auto frame_count = static_cast<int>(take.positions.size() / 48);
  for (int f = 0; f < frame_count; ++f) {
    stream.push(&take.positions[static_cast<std::size_t>(f) * 48]);
    most_in_flight = std::max(most_in_flight, stream.in_flight());
    // Polled only every 15 frames: three asks (every 5th frame) go out before any reply is taken.
    if (f % 15 == 14)
      while (stream.awaiting()) stream.poll(1000, on_match);
  }
  while (stream.awaiting()) stream.poll(1000, on_match);
  CHECK(most_in_flight == 3);
  CHECK(stream.counters().dropped == 0);
  CHECK(stream.counters().answered == stream.counters().asked);
  // Each frame answered once, whatever order the two workers answered in.
  std::sort(frames.begin(), frames.end());
  CHECK(std::adjacent_find(frames.begin(), frames.end()) == frames.end());
  CHECK(frames.size() == stream.counters().asked);
  // Matched to their own windows: a reply given to another ask's frame would miss its centre.
  CHECK(own >= answers * 8 / 10);
}

TEST_CASE("a stream that is not polled keeps one window waiting, and a stall restarts it") {
  Stage stage("stream-slow");
  const Take& take = stage.take;
  stage.options.stall_seconds = 0.2;
  stage.options.max_in_flight = 1;
  LiveStream stream(stage.client, stage.options, take.window_frames, take.fps);
  for (int f = 0; f < 50; ++f) stream.push(&take.positions[static_cast<std::size_t>(f) * 48]);
  // Frames 0..29 warm the window, 30 went at once, 31..49 each replaced the one waiting before
  // it: 18 dropped, 49 waits.
  CHECK(stream.counters().warming == 30);
  CHECK(stream.counters().asked == 1);
  CHECK(stream.counters().dropped == 18);
  std::vector<std::uint64_t> answered;
  const auto collect = [&](const StreamMatch& m, const std::string& error) {
    REQUIRE(error.empty());
    answered.push_back(m.frame);
  };
  while (stream.awaiting()) stream.poll(1000, collect);
  CHECK(answered == std::vector<std::uint64_t>{30, 49});
  // After a gap the window starts again from the next frame (50): it warms until frame 80.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (int f = 100; f < 131; ++f) stream.push(&take.positions[static_cast<std::size_t>(f) * 48]);
  CHECK(stream.counters().stalls == 1);
  CHECK(stream.counters().warming == 60);
  while (stream.awaiting()) stream.poll(1000, collect);
  CHECK(answered == std::vector<std::uint64_t>{30, 49, 80});
  CHECK(stream.counters().answered == 3);
}

TEST_CASE("a stream sends up to max_in_flight asks unpolled, then keeps one waiting") {
  Stage stage("stream-unpolled");
  const Take& take = stage.take;
  stage.options.max_in_flight = 3;
  LiveStream stream(stage.client, stage.options, take.window_frames, take.fps);
  for (int f = 0; f < 50; ++f) stream.push(&take.positions[static_cast<std::size_t>(f) * 48]);
  // Frames 0..29 warm the window, 30, 31 and 32 went at once, 33..49 each replaced the one
  // waiting before it: 16 dropped, 49 waits.
  CHECK(stream.counters().warming == 30);
  CHECK(stream.counters().asked == 3);
  CHECK(stream.in_flight() == 3);
  CHECK(stream.counters().dropped == 16);
  std::vector<std::uint64_t> answered;
  while (stream.awaiting())
    stream.poll(1000, [&](const StreamMatch& m, const std::string& error) {
      REQUIRE(error.empty());
      answered.push_back(m.frame);
    });
  std::sort(answered.begin(), answered.end());
  CHECK(answered == std::vector<std::uint64_t>{30, 31, 32, 49});
  CHECK(stream.counters().answered == 4);
}

namespace {

// Clip 2 of the tiny index read as the reader gives it: the ASF skeleton's 38 joints at 120 fps.
posetree::RawClip raw_take() {
  auto raw = posetree::read_raw_clip(
      std::string(POSETREE_SOURCE_DIR) + "/data/cmu/asf-amc/01/01_02.amc", {});
  INFO((raw.ok() ? std::string() : raw.error().message));
  REQUIRE(raw.ok());
  return std::move(raw.value());
}

posetree::client::SourceSkeleton skeleton_of(const posetree::RawClip& clip) {
  posetree::client::SourceSkeleton s;
  s.joint_names = clip.joint_names;
  s.joint_parents.assign(clip.parents.begin(), clip.parents.end());
  for (const auto& p : clip.rest)
    s.rest.insert(s.rest.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()),
                                 static_cast<float>(p.z())});
  return s;
}

}  // namespace

TEST_CASE("a take streamed as its skeleton's raw joints is mapped by the daemon and finds itself") {
  Stage stage("stream-raw");
  const posetree::RawClip clip = raw_take();
  REQUIRE(clip.fps == 120);
  REQUIRE(clip.joint_count() == 38);
  const int step = static_cast<int>(clip.fps / stage.take.fps);  // 4 stream frames an index frame
  stage.options.rate = clip.fps;
  stage.options.every = 40;
  stage.options.knn.k = 3;
  stage.options.skeleton = skeleton_of(clip);
  LiveStream stream(stage.client, stage.options, stage.take.window_frames, stage.take.fps);
  const std::size_t floats = 3 * clip.joint_count();
  std::vector<float> frame(floats);
  int own = 0, answers = 0;
  const auto frames = static_cast<int>(clip.frame_count());
  for (int f = 0; f < frames; ++f) {
    for (std::size_t i = 0; i < floats; ++i)
      frame[i] = static_cast<float>(clip.positions[static_cast<std::size_t>(f) * floats + i]);
    stream.push(frame.data());
    while (stream.awaiting())
      stream.poll(1000, [&](const StreamMatch& m, const std::string& error) {
        REQUIRE(error.empty());
        ++answers;
        const auto* best = m.knn->matches()->Get(0);
        // The window's frames at the index's rate end at m.frame / step; its code is its centre's.
        const int last = static_cast<int>(m.frame) / step;
        const int sent = std::min(stage.take.window_frames, last + 1);
        const int centre = last - (sent - 1) + sent / 2;
        if (best->clip() == 2 && std::abs(static_cast<int>(best->frame()) - centre) <= 3) ++own;
      });
  }
  CHECK(answers > 30);
  CHECK(stream.counters().answered == stream.counters().asked);
  CHECK(own >= answers * 8 / 10);
}

TEST_CASE("a raw skeleton window the joint maps cannot read is refused, naming the field") {
  Stage stage("stream-raw-refused");
  const posetree::RawClip clip = raw_take();
  const posetree::client::SourceSkeleton good = skeleton_of(clip);
  const std::size_t floats = 3 * clip.joint_count();
  std::vector<float> window(clip.positions.begin(), clip.positions.begin() + 61 * floats);
  posetree::client::KnnOptions options;
  const auto refusal = [&](const posetree::client::SourceSkeleton& s, const std::vector<float>& w) {
    const auto reply = stage.client.knn_window(w, 120, options, s);
    REQUIRE_FALSE(reply.ok());
    return reply.error();
  };
  REQUIRE(stage.client.knn_window(window, 120, options, good).ok());
  auto s = good;
  s.joint_parents.pop_back();
  CHECK_THAT(refusal(s, window), Catch::Contains("window.joint_parents has 37 entries"));
  s = good;
  s.joint_parents[5] = 7;  // a parent after its child: a cycle would hang the maps' walks
  CHECK_THAT(refusal(s, window), Catch::Contains("window.joint_parents[5] = 7"));
  s = good;
  s.rest.resize(9);
  CHECK_THAT(refusal(s, window), Catch::Contains("window.rest has 9 floats"));
  std::vector<float> ragged(window.begin(), window.end() - 1);
  CHECK_THAT(refusal(good, ragged), Catch::Contains("not a positive multiple of 114"));
  std::vector<float> nan = window;
  nan[floats + 3 * 4 + 1] = std::nanf("");
  CHECK_THAT(refusal(good, nan), Catch::Contains("window.positions frame 1 joint 4 is not finite"));
  s = good;
  for (std::string& name : s.joint_names) name = "bone" + name;  // no map places these
  CHECK_THAT(refusal(s, window), Catch::Contains("knn: window.joint_names: cannot place joints"));
}
