// posetreed keeps serving through what should not reach it: hostile messages of every kind, and
// a SIGHUP reload onto a good or a bad file.
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "daemon_process.h"
#include "daemon_test_support.h"
#include "posetree/client/client.h"

namespace {

namespace pr = posetree::protocol;
using posetree::client::Client;
using posetree::client::Reply;
using posetree::test::DaemonProcess;
using posetree::test::Direct;
using posetree::test::log_path;
using posetree::test::open_direct;
using posetree::test::raw_socket_call;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

}  // namespace

TEST_CASE("daemon refuses hostile requests with errors and keeps serving") {
  DaemonProcess daemon(kTinyIndex, log_path("hostile"));
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const auto still_serving = [&] { return client.info().ok(); };

  const std::string garbage = "this is not a flatbuffer at all, just bytes";
  Reply r = client.send_raw(garbage.data(), garbage.size(), 0);
  CHECK(r.status() == pr::StatusCode::Malformed);
  r = client.send_raw("", 0, 0);
  CHECK(r.status() == pr::StatusCode::Malformed);
  // A valid request cut short.
  {
    flatbuffers::FlatBufferBuilder b;
    const auto nodes = b.CreateVector(std::vector<int>{1, 2, 3});
    b.Finish(pr::CreateRequest(b, 9, 1, pr::RequestBody::RegionRequest,
                               pr::CreateRegionRequest(b, nodes).Union()),
             pr::kRequestIdentifier);
    r = client.send_raw(b.GetBufferPointer(), b.GetSize() - 6, 0);
    CHECK(r.status() == pr::StatusCode::Malformed);
    // A body type this daemon does not know (from a newer schema).
    flatbuffers::FlatBufferBuilder u;
    u.Finish(pr::CreateRequest(u, 10, 1, static_cast<pr::RequestBody>(77),
                               pr::CreateInfoRequest(u).Union()),
             pr::kRequestIdentifier);
    r = client.send_raw(u.GetBufferPointer(), u.GetSize(), 10);
    CHECK(r.status() == pr::StatusCode::UnknownRequest);
    flatbuffers::FlatBufferBuilder none;
    none.Finish(pr::CreateRequest(none, 11, 1), pr::kRequestIdentifier);
    r = client.send_raw(none.GetBufferPointer(), none.GetSize(), 11);
    CHECK(r.status() == pr::StatusCode::UnknownRequest);
  }
  // Oversized: 5 MiB, above the 4 MiB request limit.
  const std::vector<char> big(5u << 20, 'x');
  r = client.send_raw(big.data(), big.size(), 0);
  CHECK(r.status() == pr::StatusCode::Oversized);
  CHECK(still_serving());

  posetree::client::KnnOptions k0;
  k0.k = 0;
  CHECK(client.knn_frame(pr::FrameRef(0, 0), k0).status() == pr::StatusCode::InvalidArgument);
  k0.k = 1000000;
  CHECK(client.knn_frame(pr::FrameRef(0, 0), k0).status() == pr::StatusCode::InvalidArgument);
  posetree::client::KnnOptions ok;
  // A huge min_gap: at most one result per clip, no overflow.
  posetree::client::KnnOptions far;
  far.k = 50;
  far.min_gap = 2147483647;
  const Reply one_per_clip = client.knn_frame(pr::FrameRef(0, 0), far);
  REQUIRE(one_per_clip.ok());
  std::set<std::uint32_t> clips_seen;
  for (const pr::Match* m : *one_per_clip.body<pr::KnnResponse>()->matches())
    CHECK(clips_seen.insert(m->clip()).second);
  CHECK(clips_seen.size() == client.info().body<pr::InfoResponse>()->clips()->size());
  CHECK(client.knn_frame(pr::FrameRef(99, 0), ok).status() == pr::StatusCode::OutOfRange);
  CHECK(client.knn_frame(pr::FrameRef(0, 1u << 30), ok).status() == pr::StatusCode::OutOfRange);
  std::vector<float> nan_code(posetree::kCodeDimension, 0.0f);
  nan_code[5] = std::nanf("");
  CHECK(client.knn_code(nan_code, ok).status() == pr::StatusCode::InvalidArgument);
  CHECK(client.knn_code(std::vector<float>(7, 0.0f), ok).status() ==
        pr::StatusCode::InvalidArgument);
  CHECK(client.knn_window(std::vector<float>(47, 0.0f), 30, ok).status() ==
        pr::StatusCode::InvalidArgument);
  CHECK(client.knn_window(std::vector<float>(48 * 2000, 0.0f), 30, ok).status() ==
        pr::StatusCode::Oversized);
  CHECK(client.knn_window(std::vector<float>(48 * 61, 0.1f), -3, ok).status() ==
        pr::StatusCode::InvalidArgument);
  std::vector<float> nan_window(48 * 61, 0.1f);
  nan_window[100] = std::nanf("");
  CHECK(client.knn_window(nan_window, 30, ok).status() == pr::StatusCode::InvalidArgument);
  // A window of zeros (every bone of zero length) still gets an answer, not NaN.
  const Reply zeros = client.knn_window(std::vector<float>(48 * 61, 0.0f), 30, ok);
  REQUIRE(zeros.ok());
  for (const pr::Match* m : *zeros.body<pr::KnnResponse>()->matches())
    CHECK(std::isfinite(m->distance()));

  CHECK(client.center(-1).status() == pr::StatusCode::OutOfRange);
  CHECK(client.center(1 << 30).status() == pr::StatusCode::OutOfRange);
  CHECK(client.region({}).status() == pr::StatusCode::InvalidArgument);
  CHECK(client.region({1, -4}).status() == pr::StatusCode::OutOfRange);
  CHECK(client.region(std::vector<int>(200000, 1)).status() == pr::StatusCode::Oversized);
  CHECK(client.poses({pr::FrameRef(0, 0), pr::FrameRef(7, 0)}).status() ==
        pr::StatusCode::OutOfRange);
  CHECK(client.clip(0, 1u << 31).status() == pr::StatusCode::OutOfRange);
  posetree::client::ReclusterOptions bad;
  bad.damping = 1.5;
  CHECK(client.recluster_motions({pr::FrameRef(0, 0), pr::FrameRef(0, 9)}, bad).status() ==
        pr::StatusCode::InvalidArgument);
  bad.damping = 0.5;
  bad.preference = std::nan("");
  CHECK(client.recluster_motions({pr::FrameRef(0, 0)}, bad).status() ==
        pr::StatusCode::InvalidArgument);
  posetree::client::ReclusterOptions fine;
  CHECK(client.recluster_motions(std::vector<pr::FrameRef>(3000, pr::FrameRef(0, 1)), fine)
            .status() == pr::StatusCode::Oversized);
  CHECK(still_serving());

  // A client that vanishes with its request in flight harms nothing.
  {
    const int root = client.tree().body<pr::TreeResponse>()->root();
    Client gone(daemon.endpoint(), 1);
    (void)gone.recluster_region({root}, fine);
  }
  CHECK(still_serving());

  // REQ clients and DEALER clients without the empty frame both get answers.
  flatbuffers::FlatBufferBuilder b;
  b.Finish(
      pr::CreateRequest(b, 42, 1, pr::RequestBody::InfoRequest, pr::CreateInfoRequest(b).Union()),
      pr::kRequestIdentifier);
  const Reply by_req = raw_socket_call(daemon.endpoint(), zmq::socket_type::req, b);
  INFO(by_req.error());
  REQUIRE(by_req.ok());
  CHECK(by_req.response()->id() == 42);
  const Reply by_dealer = raw_socket_call(daemon.endpoint(), zmq::socket_type::dealer, b);
  INFO(by_dealer.error());
  CHECK(by_dealer.ok());
  // The error counters saw all of it.
  const Reply stats = client.stats();
  REQUIRE(stats.ok());
  std::uint64_t errors = 0;
  for (const pr::RequestStats* s : *stats.body<pr::StatsResponse>()->requests())
    errors += s->errors();
  CHECK(errors >= 25);
  CHECK(daemon.stop() == 0);
}

TEST_CASE("daemon reloads on SIGHUP, and keeps the old index when the new file is bad") {
  const std::string dir = posetree::test::make_temp_dir("daemon-reload");
  const std::string served = dir + "/lib.ptree";
  std::filesystem::copy_file(kTinyIndex, served);
  const std::string log = log_path("reload");
  DaemonProcess daemon(served, log);
  REQUIRE(daemon.running());
  Client client(daemon.endpoint());
  const Direct tiny = open_direct(kTinyIndex);
  REQUIRE(client.info().body<pr::InfoResponse>()->frame_count() ==
          static_cast<std::uint64_t>(tiny.view.frame_count()));

  const auto frames_served = [&] { return client.info().body<pr::InfoResponse>()->frame_count(); };
  const auto wait_for = [&](auto condition) {
    for (int i = 0; i < 100; ++i) {
      if (condition()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  };
  // A good new file: replaced atomically (rename), then SIGHUP.
  const std::string golden = posetree::test::source_path("tests/fixtures/golden-v1.ptree");
  const Direct next = open_direct(golden);
  std::filesystem::copy_file(golden, dir + "/next.ptree");
  std::filesystem::rename(dir + "/next.ptree", served);
  daemon.signal(SIGHUP);
  CHECK(wait_for(
      [&] { return frames_served() == static_cast<std::uint64_t>(next.view.frame_count()); }));

  // A corrupt file: refused, the previous index keeps serving.
  {
    std::ifstream in(golden, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    bytes[bytes.size() / 2] ^= 0x5a;
    std::ofstream(dir + "/bad.ptree", std::ios::binary) << bytes;
  }
  std::filesystem::rename(dir + "/bad.ptree", served);
  daemon.signal(SIGHUP);
  const auto log_says_refused = [&] {
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return text.find("reload refused") != std::string::npos;
  };
  CHECK(wait_for(log_says_refused));
  CHECK(frames_served() == static_cast<std::uint64_t>(next.view.frame_count()));
  CHECK(client.stats().body<pr::StatsResponse>()->reloads() == 1);
  posetree::client::KnnOptions options;
  CHECK(client.knn_frame(pr::FrameRef(0, 3), options).ok());
  CHECK(daemon.stop() == 0);
}
