// The code review's findings on the server and the client (issue 21), end to end: clients that
// never read, Recluster floods, an index overwritten in place, a reload that blocks, a long
// request beside SIGTERM, and a client whose daemon is down or answers late.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <thread>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "daemon_process.h"
#include "network_test_support.h"
#include "posetree/client/client.h"
#include "raw_peer.h"
#include "test_support.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using Clock = std::chrono::steady_clock;
using posetree::client::Client;
using posetree::client::Reply;
using posetree::test::DaemonProcess;
using posetree::test::RawPeer;
using posetree::test::network::request_bytes;
using posetree::test::network::stats_of;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

std::string log_path(const std::string& name) {
  return posetree::test::make_temp_dir("daemon-review-log") + "/" + name + ".log";
}

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A Recluster of `m` motions (repeats of the tiny index's frames) that never stops early.
std::vector<std::uint8_t> long_recluster(std::uint64_t id, std::uint32_t m,
                                         std::uint32_t iterations, std::uint32_t timeout_ms = 0) {
  return request_bytes(
      id, pr::RequestBody::ReclusterRequest,
      [&](fb::FlatBufferBuilder& b) {
        std::vector<pr::FrameRef> motions;
        for (std::uint32_t i = 0; i < m; ++i) motions.emplace_back(i % 3, i % 37);
        const auto list = b.CreateVectorOfStructs(motions);
        pr::ReclusterRequestBuilder r(b);
        r.add_motions(list);
        r.add_max_iter(iterations);
        r.add_convergence_iter(iterations);
        return r.Finish().Union();
      },
      timeout_ms);
}

}  // namespace

TEST_CASE("a client that never reads its replies costs the daemon a bounded queue") {
  DaemonProcess daemon(kTinyIndex, log_path("never-reads"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const std::uint64_t rss_before = stats_of(client.stats())->rss_kib();
  {
    // Whole clips (~80 KB a reply), 3000 of them, and not one read.
    RawPeer hostile(daemon.endpoint(), /*rcvhwm=*/1);
    const auto clip = request_bytes(1, pr::RequestBody::ClipRequest, [](fb::FlatBufferBuilder& b) {
      return pr::CreateClipRequest(b, 0, 0).Union();
    });
    for (int i = 0; i < 3000; ++i) hostile.send(clip);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    // A well-behaved client is still answered, and quickly.
    posetree::client::KnnOptions options;
    double worst = 0;
    for (int i = 0; i < 20; ++i) {
      const auto start = Clock::now();
      REQUIRE(client.knn_frame(pr::FrameRef(1, 10 + i), options).ok());
      worst = std::max(worst, seconds_since(start));
    }
    CHECK(worst < 0.1);
    const Reply during = client.stats();
    const pr::StatsResponse* s = stats_of(during);
    CHECK(s->dropped_replies() > 0);
    // At most max_queued_replies (32) replies wait in the daemon; ZeroMQ's default is 1000.
    CHECK(s->rss_kib() < rss_before + 40 * 1024);
    INFO("rss before " << rss_before << " KiB, during " << s->rss_kib() << " KiB, dropped "
                       << s->dropped_replies());
  }
  CHECK(daemon.stop() == 0);
}

TEST_CASE("work goes to an idle worker, not round-robin behind a long Recluster") {
  DaemonProcess daemon(kTinyIndex, log_path("idle-workers"), 2);
  REQUIRE(daemon.running());
  RawPeer slow(daemon.endpoint());
  const auto started = Clock::now();
  slow.send(long_recluster(1, 2000, 200));  // seconds of AP on one worker
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // While it runs, every KNN goes through the pool, and the other worker takes each at once.
  Client client(daemon.endpoint());
  posetree::client::KnnOptions options;
  double worst = 0;
  for (int i = 0; i < 6; ++i) {
    const auto start = Clock::now();
    const Reply knn = client.knn_frame(pr::FrameRef(0, 20 + i), options);
    REQUIRE(knn.ok());
    worst = std::max(worst, seconds_since(start));
  }
  const Reply done = slow.receive(60000);
  REQUIRE(done.ok());
  const double recluster_seconds = seconds_since(started);
  INFO("recluster " << recluster_seconds << " s, slowest KNN beside it " << worst << " s");
  CHECK(recluster_seconds > 0.5);
  CHECK(worst < recluster_seconds / 4);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("a Recluster flood gets Busy replies, and queued work past its deadline is dropped") {
  DaemonProcess daemon(kTinyIndex, log_path("flood"), 1);
  REQUIRE(daemon.running());
  RawPeer flood(daemon.endpoint());
  // One client, twenty long requests at once (each runs past its 300 ms): its share (8) is
  // taken, the rest are Busy.
  for (std::uint64_t id = 1; id <= 20; ++id) flood.send(long_recluster(id, 1000, 200, 300));
  int busy = 0;
  int answered = 0;
  for (int i = 0; i < 20; ++i) {
    const Reply r = flood.receive(5000);
    if (r.status() == pr::StatusCode::Busy) ++busy;
    if (r.response() != nullptr && r.status() != pr::StatusCode::Busy) ++answered;
    if (r.response() == nullptr) break;  // the expired ones are never answered
  }
  CHECK(busy == 12);
  Client client(daemon.endpoint());
  const pr::StatsResponse* s = stats_of(client.stats());
  CHECK(s->busy() == 12);
  // The first ran; the others waited past their 300 ms and were dropped unanswered, or stopped.
  CHECK(s->expired() + static_cast<std::uint64_t>(answered) == 8);
  CHECK(s->expired() >= 5);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("SIGTERM stops the daemon promptly while a long Recluster runs, with one thread too") {
  DaemonProcess daemon(kTinyIndex, log_path("stop-during-recluster"), 1);
  REQUIRE(daemon.running());
  RawPeer slow(daemon.endpoint());
  slow.send(long_recluster(1, 2000, 200));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  // The main loop is free: it still answers while the worker clusters.
  Client client(daemon.endpoint(), 1000);
  CHECK(client.info().ok());
  const auto start = Clock::now();
  CHECK(daemon.stop() == 0);
  // The Recluster alone takes seconds; the daemon stops at its next iteration (margin for load).
  CHECK(seconds_since(start) < 1.5);
}

TEST_CASE("Stats latency counts the time a request waited for a worker") {
  DaemonProcess daemon(kTinyIndex, log_path("queue-time"), 1);
  REQUIRE(daemon.running());
  Client client(daemon.endpoint(), 60000);
  // Recluster's p50 or p99 latency so far.
  const auto recluster_latency = [&](bool p99) {
    const pr::StatsResponse* s = stats_of(client.stats());
    for (const auto* row : *s->requests())
      if (row->type()->str() == "recluster") return p99 ? row->p99_us() : row->p50_us();
    return 0.0;
  };
  std::vector<std::unique_ptr<RawPeer>> peers;
  for (int p = 0; p < 3; ++p) peers.push_back(std::make_unique<RawPeer>(daemon.endpoint()));
  // Three Reclusters one after another: the median is one run (one slow run on a busy machine
  // does not move it, as it moved a single one).
  for (std::uint64_t r = 0; r < 3; ++r) {
    peers[0]->send(long_recluster(r + 1, 1000, 200));
    REQUIRE(peers[0]->receive(60000).ok());
  }
  const double alone = recluster_latency(false);
  // Three at once on one worker: the last waits for two runs before its own.
  for (std::uint64_t p = 0; p < 3; ++p) peers[p]->send(long_recluster(p + 4, 1000, 200));
  for (auto& peer : peers) REQUIRE(peer->receive(60000).ok());
  const double queued = recluster_latency(true);
  INFO("one run alone " << alone << " us; the slowest of three queued " << queued << " us");
  CHECK(alone > 0);
  CHECK(queued > 1.8 * alone);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("an index overwritten in place is served from a private copy until SIGHUP") {
  const std::string dir = posetree::test::make_temp_dir("in-place");
  const std::string path = dir + "/lib.ptree";
  std::filesystem::copy_file(kTinyIndex, path);
  DaemonProcess daemon(path, log_path("in-place"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const Reply before = client.clip(2, 0, 50);
  REQUIRE(before.ok());
  const std::vector<float> expected(before.body<pr::ClipResponse>()->positions()->begin(),
                                    before.body<pr::ClipResponse>()->positions()->end());
  {
    // `cp new lib.ptree` opens with O_TRUNC and writes a little at a time: stop half-way.
    std::ifstream golden(std::string(POSETREE_SOURCE_DIR) + "/tests/fixtures/golden-v1.ptree",
                         std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(golden)), {});
    std::ofstream out(path, std::ios::binary | std::ios::trunc);  // waits for the daemon's lease
    out.write(bytes.data(), 4096);
    out.flush();
    // Every page the daemon read is now past the end of the file, or other bytes.
    const Reply clip = client.clip(2, 0, 50);
    REQUIRE(clip.ok());
    const auto* positions = clip.body<pr::ClipResponse>()->positions();
    CHECK(std::vector<float>(positions->begin(), positions->end()) == expected);
    posetree::client::KnnOptions options;
    const Reply knn = client.knn_frame(pr::FrameRef(2, 30), options);
    REQUIRE(knn.ok());
    CHECK(knn.body<pr::KnnResponse>()->matches()->Get(0)->frame() == 30);
    out.write(bytes.data() + 4096, static_cast<std::streamsize>(bytes.size() - 4096));
  }
  CHECK(stats_of(client.stats())->detached_copies() == 1);
  daemon.signal(SIGHUP);
  bool reloaded = false;
  for (int i = 0; i < 100 && !reloaded; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const Reply info = client.info();
    reloaded = info.ok() && info.body<pr::InfoResponse>()->frame_count() == 38;
  }
  CHECK(reloaded);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("a reload that blocks leaves the daemon answering") {
  const std::string dir = posetree::test::make_temp_dir("blocked-reload");
  const std::string path = dir + "/lib.ptree";
  std::filesystem::copy_file(kTinyIndex, path);
  DaemonProcess daemon(path, log_path("blocked-reload"));
  REQUIRE(daemon.running());
  // The new "index" is a FIFO: opening it blocks until a writer comes, as a slow disk would.
  const std::string fifo = dir + "/next.ptree";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  std::filesystem::rename(fifo, path);
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  Client client(daemon.endpoint(), 2000);
  const auto start = Clock::now();
  const Reply info = client.info();
  CHECK(info.ok());
  CHECK(seconds_since(start) < 0.5);
  // Unblock the reload: the writer closes at once, and the FIFO is no index.
  const int fd = ::open(path.c_str(), O_WRONLY);
  REQUIRE(fd >= 0);
  ::close(fd);
  bool refused = false;
  for (int i = 0; i < 100 && !refused; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const Reply stats = client.stats();
    refused = stats.ok() && stats.body<pr::StatsResponse>()->reload_refused() == 1;
  }
  CHECK(refused);
  CHECK(client.info().body<pr::InfoResponse>()->frame_count() == 1205);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("a client whose daemon is down times out and leaves nothing queued for later") {
  std::string endpoint;
  {
    zmq::context_t context;
    zmq::socket_t probe(context, zmq::socket_type::router);
    probe.bind("tcp://127.0.0.1:*");
    endpoint = probe.get(zmq::sockopt::last_endpoint);
  }
  Client client(endpoint, 200);
  for (int i = 0; i < 3; ++i) {
    const auto start = Clock::now();
    const Reply r = client.info();
    CHECK_FALSE(r.ok());
    CHECK(seconds_since(start) < 1.0);
  }
  zmq::context_t context;
  zmq::socket_t server(context, zmq::socket_type::router);
  server.set(zmq::sockopt::linger, 0);
  server.bind(endpoint);
  // Nothing the client tried while the daemon was down arrives now.
  zmq::pollitem_t item{server.handle(), 0, ZMQ_POLLIN, 0};
  CHECK(zmq::poll(&item, 1, std::chrono::milliseconds(700)) == 0);
}

TEST_CASE("a late reply to a timed-out request never answers the next one") {
  zmq::context_t context;
  zmq::socket_t server(context, zmq::socket_type::router);
  server.set(zmq::sockopt::linger, 0);
  server.bind("tcp://127.0.0.1:*");
  const std::string endpoint = server.get(zmq::sockopt::last_endpoint);
  const auto receive = [&](std::vector<zmq::message_t>& frames) {
    frames.clear();
    zmq::pollitem_t item{server.handle(), 0, ZMQ_POLLIN, 0};
    if (zmq::poll(&item, 1, std::chrono::milliseconds(3000)) == 0) return false;
    bool more = true;
    while (more) {
      frames.emplace_back();
      (void)server.recv(frames.back());
      more = frames.back().more();
    }
    return true;
  };
  const auto respond = [&](const zmq::message_t& peer, std::uint64_t id, pr::StatusCode status) {
    fb::FlatBufferBuilder b;
    b.Finish(pr::CreateResponse(b, id, status), pr::kResponseIdentifier);
    server.send(zmq::buffer(peer.to_string()), zmq::send_flags::sndmore);
    server.send(zmq::const_buffer(nullptr, 0), zmq::send_flags::sndmore);
    server.send(zmq::const_buffer(b.GetBufferPointer(), b.GetSize()), zmq::send_flags::none);
  };
  Client client(endpoint, 300);
  // An unreadable request the "daemon" answers only after the client gave up (with id 0).
  const std::string garbage = "not a request";
  std::vector<zmq::message_t> first;
  auto timed_out = std::async(std::launch::async,
                              [&] { return client.send_raw(garbage.data(), garbage.size(), 0); });
  REQUIRE(receive(first));
  REQUIRE_FALSE(timed_out.get().ok());
  auto info = std::async(std::launch::async, [&] { return client.info(); });
  std::vector<zmq::message_t> second;
  REQUIRE(receive(second));
  respond(first[0], 0, pr::StatusCode::Malformed);  // late, to the earlier request
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto* request = fb::GetRoot<pr::Request>(second.back().data());
  respond(second[0], request->id(), pr::StatusCode::Ok);
  const Reply answer = info.get();
  CHECK(answer.ok());
  CHECK(answer.response()->id() == request->id());
}
