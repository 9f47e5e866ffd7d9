// posetreed as a shared network service (issue 18): CURVE keys and their reload, the refusal of
// an unauthenticated bind beyond loopback, the byte budget of unsent replies and the connection
// cap, each with the Stats counter that shows it.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "daemon_process.h"
#include "network_test_support.h"
#include "posetree/client/client.h"
#include "posetree/client/curve_keys.h"
#include "raw_peer.h"
#include "test_support.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
namespace pc = posetree::client;
using namespace posetree::test::network;
using Clock = std::chrono::steady_clock;
using pc::Client;
using pc::Reply;
using posetree::test::DaemonProcess;
using posetree::test::RawPeer;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

std::string temp_dir() {
  return posetree::test::make_temp_dir("daemon-network");
}

}  // namespace

TEST_CASE("key files: keygen's pair reads back, and a bad key names the file and line") {
  const std::string dir = temp_dir();
  const pc::CurveKeyFile keys = make_keys(dir + "/a");
  const pc::CurveKeyFile pair = pc::read_curve_key_file(dir + "/a.key", true);
  REQUIRE(pair.ok());
  CHECK(pair.public_key == keys.public_key);
  CHECK(pair.secret_key == keys.secret_key);
  const pc::CurveKeyFile pub = pc::read_curve_key_file(dir + "/a.pub", false);
  REQUIRE(pub.ok());
  CHECK(pub.public_key == keys.public_key);
  CHECK(pub.secret_key.empty());
  CHECK(pc::read_curve_key_file(dir + "/a.pub", true).error ==
        dir + "/a.pub: no secret-key line: this is a public-key file, a key pair is needed");
  // Never overwritten.
  CHECK(pc::write_curve_key_files(keys, dir + "/a").find("a.key: File exists") !=
        std::string::npos);
  // czmq's certificate layout reads too.
  const std::string czmq = posetree::test::write_temp_file(
      "czmq.cert", "metadata\ncurve\n    public-key = \"" + keys.public_key + "\"\n");
  CHECK(pc::read_curve_key_file(czmq, false).public_key == keys.public_key);
  const std::string bad = posetree::test::write_temp_file(
      "bad.key", "# comment\npublic-key = \"" + keys.public_key.substr(0, 39) + "\"\n");
  CHECK(pc::read_curve_key_file(bad, false).error ==
        bad + ":2: public-key is not a 40-character Z85 key");
  const std::string authorized = posetree::test::write_temp_file(
      "authorized", "# studio\n" + keys.public_key + "  # stage pc\n\npublic-key = \"" +
                        make_keys(dir + "/b").public_key + "\"\nnot-a-key\n");
  const pc::AuthorizedKeys listed = pc::read_authorized_keys(authorized);
  CHECK(listed.error == authorized + ":5: not a 40-character Z85 public key (one key a line)");
  CHECK(listed.public_keys.size() == 2);
}

TEST_CASE("a bind beyond loopback refuses to start without a server key unless --insecure") {
  const std::string dir = temp_dir();
  DaemonProcess refused(kTinyIndex, dir + "/refused.log", 1, {"--bind", "tcp://0.0.0.0:*"});
  CHECK_FALSE(refused.running());
  CHECK(refused.early_exit_status() == 2);
  CHECK(read_text(dir + "/refused.log").find("give --curve-server-key FILE") != std::string::npos);

  DaemonProcess orphan_keys(kTinyIndex, dir + "/orphan.log", 1,
                            {"--authorized-keys", dir + "/none"});
  CHECK_FALSE(orphan_keys.running());
  CHECK(read_text(dir + "/orphan.log").find("needs --curve-server-key") != std::string::npos);

  DaemonProcess insecure(kTinyIndex, dir + "/insecure.log", 1,
                         {"--bind", "tcp://0.0.0.0:*", "--insecure"});
  REQUIRE(insecure.running());
  CHECK(read_text(dir + "/insecure.log").find("without authentication") != std::string::npos);
  // The endpoint reads 0.0.0.0; loopback reaches it.
  const std::string port = insecure.endpoint().substr(insecure.endpoint().rfind(':'));
  Client client("tcp://127.0.0.1" + port, 3000);
  CHECK(client.info().ok());
  CHECK(insecure.stop() == 0);
}

TEST_CASE(
    "CURVE: a listed key is answered, an unlisted key and a plain client are not, and SIGHUP "
    "reloads the keys") {
  REQUIRE(pc::curve_available());
  const std::string dir = temp_dir();
  const pc::CurveKeyFile server = make_keys(dir + "/server");
  const pc::CurveKeyFile alice = make_keys(dir + "/alice");
  const pc::CurveKeyFile bob = make_keys(dir + "/bob");
  const std::string authorized = dir + "/authorized";
  std::ofstream(authorized) << read_text(dir + "/alice.pub");
  DaemonProcess daemon(kTinyIndex, dir + "/curve.log", 2,
                       {"--bind", "tcp://0.0.0.0:*", "--curve-server-key", dir + "/server.key",
                        "--authorized-keys", authorized});
  REQUIRE(daemon.running());
  const std::string endpoint = loopback_endpoint(daemon);

  Client listed(endpoint, 3000, client_keys(server, alice));
  REQUIRE(listed.info().ok());
  {
    Client unlisted(endpoint, 700, client_keys(server, bob));
    const Reply r = unlisted.info();
    CHECK(r.response() == nullptr);
    CHECK(r.error().find("refused this client's CURVE key") != std::string::npos);
    Client plain(endpoint, 700);
    CHECK(plain.info().response() == nullptr);
    // The right client key but the wrong server key: no handshake either.
    Client wrong_server(endpoint, 700, client_keys(bob, alice));
    CHECK(wrong_server.info().response() == nullptr);
  }
  CHECK(stats_of(listed.stats())->refused_auth() >= 1);

  // Bob replaces Alice: Bob is answered, and Alice's open connection no longer is.
  std::ofstream(authorized, std::ios::trunc) << "# bob only\n" << bob.public_key << "\n";
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Client bob_client(endpoint, 3000, client_keys(server, bob));
  CHECK(bob_client.info().ok());
  const std::uint64_t refused_before = stats_of(bob_client.stats())->refused_auth();
  Client alice_again(endpoint, 700, client_keys(server, alice));
  CHECK(alice_again.info().response() == nullptr);
  CHECK(listed.info().response() == nullptr);
  CHECK(stats_of(bob_client.stats())->refused_auth() >= refused_before + 2);

  // A file that no longer reads keeps the keys it had.
  std::ofstream(authorized, std::ios::trunc) << "garbage\n";
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  CHECK(bob_client.info().ok());
  CHECK(read_text(dir + "/curve.log").find("keeping the previous authorized keys") !=
        std::string::npos);
  CHECK(daemon.stop() == 0);
}

TEST_CASE(
    "50 clients that never read hold at most the reply byte budget, counted, and a reading "
    "client is still answered") {
  const std::string dir = temp_dir();
  constexpr std::uint64_t kTotal = 8u << 20;
  DaemonProcess daemon(kTinyIndex, dir + "/budget.log", 2,
                       {"--max-total-reply-bytes", std::to_string(kTotal)});
  REQUIRE(daemon.running());
  Client client(daemon.endpoint(), 5000);
  const std::uint64_t rss_before = stats_of(client.stats())->rss_kib();
  // The longest clip whole: ~190 KB a reply, beyond what a reading client always gets (64 KiB).
  const Reply info = client.info();
  REQUIRE(info.ok());
  std::uint32_t longest = 0, most_frames = 0;
  for (std::uint32_t c = 0; c < info.body<pr::InfoResponse>()->clips()->size(); ++c) {
    const std::uint32_t frames = info.body<pr::InfoResponse>()->clips()->Get(c)->frame_count();
    if (frames > most_frames) std::tie(longest, most_frames) = std::make_pair(c, frames);
  }
  REQUIRE(most_frames * 16 * 3 * 4 > 2 * (64u << 10));
  const auto clip = request_bytes(7, pr::RequestBody::ClipRequest, [&](fb::FlatBufferBuilder& b) {
    return pr::CreateClipRequest(b, longest, 0).Union();
  });
  {
    std::vector<std::unique_ptr<RawPeer>> hostile;
    for (int p = 0; p < 50; ++p) {
      hostile.push_back(std::make_unique<RawPeer>(daemon.endpoint(), 1));
      for (int i = 0; i < 100; ++i) hostile.back()->send(clip);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2000));
    const Reply during = client.stats();
    const pr::StatsResponse* s = stats_of(during);
    INFO("rss before " << rss_before << " KiB, during " << s->rss_kib() << " KiB, queued "
                       << s->queued_reply_bytes() << " bytes, refused "
                       << s->refused_reply_bytes());
    CHECK(s->queued_reply_bytes() > kTotal / 2);
    CHECK(s->queued_reply_bytes() <= kTotal + 51 * (64u << 10));
    CHECK(s->refused_reply_bytes() > 0);
    CHECK(s->dropped_replies() > 0);
    CHECK(s->connections() >= 51);
    CHECK(s->rss_kib() < rss_before + (kTotal >> 10) + 48 * 1024);
    // KNN replies are small: answered whatever the others hold, and quickly.
    posetree::client::KnnOptions options;
    double worst = 0;
    for (int i = 0; i < 20; ++i) {
      const auto start = Clock::now();
      REQUIRE(client.knn_frame(pr::FrameRef(1, 10 + i), options).ok());
      worst = std::max(worst, std::chrono::duration<double>(Clock::now() - start).count());
    }
    CHECK(worst < 0.1);
    // A big reply to a reading client gets Busy while the budget is held, naming the option. The
    // hostile peers ask again first: what their kernels took since has left room for a reply.
    for (auto& peer : hostile)
      for (int i = 0; i < 3; ++i) peer->send(clip);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const std::uint64_t queued_now = stats_of(client.stats())->queued_reply_bytes();
    const Reply refused = client.clip(longest);
    INFO("queued before the clip " << queued_now << ", reply status "
                                   << static_cast<int>(refused.status()) << " " << refused.error());
    CHECK(refused.status() == pr::StatusCode::Busy);
    CHECK(refused.error().find("--max-total-reply-bytes") != std::string::npos);
  }
  // The hostile peers are gone: every byte they held is given back, exactly.
  std::uint64_t queued = 1;
  for (int i = 0; i < 40 && queued != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    queued = stats_of(client.stats())->queued_reply_bytes();
  }
  CHECK(queued == 0);
  CHECK(client.clip(longest).ok());
  CHECK(daemon.stop() == 0);
}

TEST_CASE(
    "connections beyond --max-connections are closed at the handshake, counted, and let in "
    "once others leave") {
  const std::string dir = temp_dir();
  DaemonProcess daemon(kTinyIndex, dir + "/cap.log", 1, {"--max-connections", "8"});
  REQUIRE(daemon.running());
  Client probe(daemon.endpoint(), 3000);
  REQUIRE(probe.info().ok());  // connection 1 of 8
  std::vector<std::unique_ptr<RawPeer>> peers;
  int answered = 0;
  for (int p = 0; p < 12; ++p) {
    peers.push_back(std::make_unique<RawPeer>(daemon.endpoint(), 1));
    peers.back()->send(info_request(100 + p));
    if (peers.back()->answered(p < 7 ? 3000 : 500)) ++answered;
  }
  CHECK(answered == 7);
  const auto stats = probe.stats();  // s points into it
  const pr::StatsResponse* s = stats_of(stats);
  CHECK(s->refused_connections() >= 5);
  CHECK(s->connections() <= 9);
  // Three leave: three new connections get in (a refused ZeroMQ peer does not retry by itself;
  // the client library's reconnect after a timeout does), and a fourth does not.
  const std::uint64_t before = s->connections();
  peers.erase(peers.begin(), peers.begin() + 3);
  // The daemon learns of a disconnect from its socket monitor, later under load: wait for it.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (stats_of(probe.stats())->connections() + 3 > before &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int late = 0;
  for (int p = 0; p < 4; ++p) {
    peers.push_back(std::make_unique<RawPeer>(daemon.endpoint(), 1));
    peers.back()->send(info_request(200 + p));
    late += peers.back()->answered(p < 3 ? 3000 : 500) ? 1 : 0;
  }
  CHECK(late == 3);
  CHECK(daemon.stop() == 0);
}

TEST_CASE(
    "a client whose kernel holds --max-unacked-reply-bytes of its unread replies gets no more "
    "answered, though ZeroMQ's queue for it has room") {
  const std::string dir = temp_dir();
  // ZeroMQ's queue and the byte budgets far too big to bound it: only the kernel's count can.
  const std::vector<std::string> roomy = {"--max-queued-replies",     "100000",
                                          "--max-queued-reply-bytes", "1000000000",
                                          "--max-total-reply-bytes",  "1000000000"};
  const auto info_served_of_flood = [&](const std::string& unacked) {
    std::vector<std::string> args = roomy;
    args.insert(args.end(), {"--max-unacked-reply-bytes", unacked});
    DaemonProcess daemon(kTinyIndex, dir + "/unacked" + unacked + ".log", 1, args);
    REQUIRE(daemon.running());
    Client client(daemon.endpoint(), 5000);
    const Reply info = client.info();
    REQUIRE(info.ok());
    const std::size_t reply_bytes = info.bytes().size();
    std::uint64_t served = 0, dropped = 0;
    {
      RawPeer hostile(daemon.endpoint(), /*rcvhwm=*/1);
      // Slowly enough that ZeroMQ hands each reply to the kernel before the next request comes:
      // its own queue for the peer stays short, and only the kernel's count grows.
      constexpr int kSent = 2000;
      for (int i = 0; i < kSent; ++i) {
        hostile.send(info_request(100 + i));
        std::this_thread::sleep_for(std::chrono::microseconds(500));
      }
      // Until the daemon has read every request (each is answered or dropped).
      for (int wait = 0; wait < 100 && served + dropped < kSent; ++wait) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        const Reply stats = client.stats();
        const pr::StatsResponse* s = stats_of(stats);
        dropped = s->dropped_replies();
        for (const pr::RequestStats* r : *s->requests())
          if (r->type()->str() == "info") served = r->served() - 1;  // less the client's own
      }
      INFO("Info reply " << reply_bytes << " bytes; served " << served << ", dropped " << dropped);
      CHECK(served + dropped == kSent);
    }
    CHECK(daemon.stop() == 0);
    return std::make_pair(served, reply_bytes);
  };
  // Without the check every request is answered: ZeroMQ queues what the kernel cannot take.
  CHECK(info_served_of_flood("0").first == 2000);
  // With it, answers stop once 64 KiB sit unacknowledged: what the peer's 4 KiB receive buffer
  // (doubled by the kernel), the daemon's send buffer and ZeroMQ hold in between, no more.
  const auto [served, reply_bytes] = info_served_of_flood("65536");
  CHECK(served < 2000 / 2);
  CHECK(served * reply_bytes < 4u << 20);
}
