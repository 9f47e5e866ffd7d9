// posetreed replicas behind posetree-broker (issue 22): registration and answers equal to one
// daemon's, a replica dropped within a second of its last heartbeat, a replica killed under load
// without a failed request, a replica of another build refused, and hostile frames on both of
// the broker's sides answered or dropped while it keeps serving.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <thread>
#include <tuple>
#include <vector>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "daemon_process.h"
#include "posetree/client/client.h"
#include "posetree/client/curve_keys.h"
#include "test_support.h"

namespace {

namespace pr = posetree::protocol;
namespace pc = posetree::client;
using Clock = std::chrono::steady_clock;
using pc::Client;
using pc::Reply;
using posetree::test::DaemonProcess;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;
constexpr const char* kLevelsIndex = POSETREE_LEVELS_TEST_INDEX;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Waits up to `ms` for `pattern` to appear in the file; returns the first match (empty: none).
std::smatch wait_for_log(const std::string& path, const std::string& pattern, int ms,
                         std::string& text) {
  const std::regex re(pattern);
  std::smatch match;
  for (const auto end = Clock::now() + std::chrono::milliseconds(ms); Clock::now() < end;) {
    text = read_text(path);
    if (std::regex_search(text, match, re)) return match;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return match;
}

int count_of(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1))
    ++n;
  return n;
}

// Waits up to `ms` for `needle` to appear `n` times in the file; returns how often it did.
int wait_for_count(const std::string& path, const std::string& needle, int n, int ms) {
  int seen = 0;
  for (const auto end = Clock::now() + std::chrono::milliseconds(ms); Clock::now() < end;) {
    seen = count_of(read_text(path), needle);
    if (seen >= n) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return seen;
}

// A broker on free loopback ports, and replicas of `index` registered with it.
struct ReplicaSet {
  std::string dir = posetree::test::make_temp_dir("broker");
  std::unique_ptr<DaemonProcess> broker;
  std::vector<std::unique_ptr<DaemonProcess>> replicas;

  explicit ReplicaSet(std::vector<std::string> broker_args = {}) {
    broker_args.insert(broker_args.end(),
                       {"--bind", "tcp://127.0.0.1:*", "--backend", "tcp://127.0.0.1:*"});
    broker = std::make_unique<DaemonProcess>(POSETREE_BROKER_PATH, broker_args, log("broker"));
    REQUIRE(broker->running());
    REQUIRE(!broker->second_endpoint().empty());
  }
  std::string log(const std::string& name) const { return dir + "/" + name + ".log"; }
  std::string replica_log(std::size_t r) const { return log("replica" + std::to_string(r)); }
  DaemonProcess& add(const std::string& index = kTinyIndex, int wait_ms = 10000,
                     const std::vector<std::string>& extra = {}) {
    const std::string name = "replica" + std::to_string(replicas.size());
    std::vector<std::string> args = {"--index", index,          "--threads",
                                     "1",       "--replica-of", broker->second_endpoint()};
    args.insert(args.end(), extra.begin(), extra.end());
    replicas.push_back(std::make_unique<DaemonProcess>(POSETREED_PATH, args, log(name), wait_ms));
    return *replicas.back();
  }
  const std::string& endpoint() const { return broker->endpoint(); }
};

using Matches = std::vector<std::tuple<std::uint32_t, std::uint32_t, float>>;

Matches matches_of(const Reply& reply) {
  Matches out;
  if (!reply.ok()) return out;
  for (const auto* m : *reply.body<pr::KnnResponse>()->matches())
    out.emplace_back(m->clip(), m->frame(), m->distance());
  return out;
}

std::uint64_t knn_served(const Reply& stats) {
  REQUIRE(stats.ok());
  for (const auto* t : *stats.body<pr::StatsResponse>()->requests())
    if (t->type()->str() == "knn") return t->served();
  return 0;
}

// The same calls to both clients (so the same request ids): every reply but Stats byte for byte.
void require_same_answers(Client& direct, Client& brokered) {
  pc::KnnOptions knn;
  knn.k = 7;
  pc::KnnOptions exact = knn;
  exact.exact = true;
  pc::ReclusterOptions recluster;
  const std::vector<pr::FrameRef> motions = {pr::FrameRef(0, 10), pr::FrameRef(1, 20),
                                             pr::FrameRef(2, 30), pr::FrameRef(0, 200)};
  const std::vector<std::function<Reply(Client&)>> calls = {
      [](Client& c) { return c.info(); },
      [](Client& c) { return c.tree(); },
      [](Client& c) { return c.center(3); },
      [](Client& c) {
        return c.region({1, 2});
      },
      [&](Client& c) { return c.knn_frame(pr::FrameRef(0, 40), knn); },
      [&](Client& c) { return c.knn_frame(pr::FrameRef(1, 100), exact); },
      [&](Client& c) { return c.knn_frame(pr::FrameRef(2, 5), knn); },
      [&](Client& c) { return c.poses(motions); },
      [](Client& c) { return c.clip(1, 10, 50); },
      [&](Client& c) { return c.recluster_motions(motions, recluster); },
      [](Client& c) { return c.center(1 << 30); },  // an error, relayed alike
  };
  for (std::size_t i = 0; i < calls.size(); ++i) {
    INFO("call " << i);
    const Reply a = calls[i](direct);
    const Reply b = calls[i](brokered);
    REQUIRE(a.response() != nullptr);
    REQUIRE(b.response() != nullptr);
    CHECK(a.bytes() == b.bytes());
  }
}

}  // namespace

TEST_CASE("broker: replicas register, share the load, and answer what one daemon answers",
          "[broker]") {
  ReplicaSet set;
  set.add();
  set.add();
  std::string text;
  CHECK(wait_for_count(set.log("broker"), "registered: build", 2, 1000) == 2);
  DaemonProcess direct(kTinyIndex, set.log("direct"), 1);
  REQUIRE(direct.running());
  Client to_daemon(direct.endpoint());
  Client through_broker(set.endpoint());
  require_same_answers(to_daemon, through_broker);

  // One client, one request at a time: each goes to the replica used least recently.
  Client client(set.endpoint());
  pc::KnnOptions knn;
  for (std::uint32_t i = 0; i < 20; ++i) REQUIRE(client.knn_frame(pr::FrameRef(0, i), knn).ok());
  const std::uint64_t first = knn_served(client.stats());
  const std::uint64_t second = knn_served(client.stats());
  CHECK(first + second == 20 + 3);  // and the three of require_same_answers
  CHECK(first >= 10);
  CHECK(second >= 10);
}

TEST_CASE("broker: a replica whose heartbeats stop is dropped within a second, and comes back",
          "[broker]") {
  ReplicaSet set({"--heartbeat-ms", "250", "--liveness", "3"});
  DaemonProcess& replica = set.add();
  Client client(set.endpoint(), 3000);
  REQUIRE(client.info().ok());
  replica.signal(SIGSTOP);  // alive to the kernel (its connection stays), silent to the broker
  const auto stopped = Clock::now();
  std::string text;
  const std::smatch dropped = wait_for_log(
      set.log("broker"), "dropped replica [0-9a-f]+: no heartbeat for ([0-9]+) ms", 3000, text);
  const auto seen = Clock::now();
  replica.signal(SIGCONT);
  REQUIRE(!dropped.empty());
  // The broker's own measure, from the last heartbeat it had; and ours, from the stop.
  CHECK(std::stoi(dropped[1].str()) < 1000);
  CHECK(seen - stopped < std::chrono::milliseconds(1500));
  // Back from its stop, the replica hears "unknown" and registers again.
  CHECK(wait_for_count(set.log("broker"), "registered: build", 2, 3000) == 2);
  CHECK(client.info().ok());
}

TEST_CASE("broker: a replica killed under load costs no failed request", "[broker]") {
  ReplicaSet set;
  set.add();
  set.add();
  DaemonProcess direct(kTinyIndex, set.log("direct"), 1);
  REQUIRE(direct.running());
  // What one daemon answers for each of the frames the clients ask about.
  std::vector<Matches> expected;
  pc::KnnOptions knn;
  knn.k = 5;
  {
    Client c(direct.endpoint());
    for (std::uint32_t f = 0; f < 16; ++f) {
      expected.push_back(matches_of(c.knn_frame({0, f * 4}, knn)));  // clip 0 has 80 frames
      REQUIRE(!expected.back().empty());
    }
  }
  std::atomic<bool> stop{false};
  std::atomic<int> failed{0}, wrong{0}, answered{0};
  std::atomic<std::uint64_t> retries{0};
  std::vector<std::thread> clients;
  for (int t = 0; t < 4; ++t) {
    clients.emplace_back([&, t] {
      Client c(set.endpoint(), 4000);
      c.set_attempts(4);  // 1 s each
      for (std::uint32_t i = static_cast<std::uint32_t>(t); !stop; ++i) {
        const Reply r = c.knn_frame({0, (i % 16) * 4}, knn);
        if (!r.ok())
          ++failed;
        else if (matches_of(r) != expected[i % 16])
          ++wrong;
        else
          ++answered;
      }
      retries += c.retries();
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  const int before = answered.load();
  set.replicas[0]->kill_now();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  stop = true;
  for (std::thread& t : clients) t.join();
  INFO("answered " << answered << " (" << before << " before the kill), retries " << retries);
  CHECK(failed == 0);
  CHECK(wrong == 0);
  CHECK(before > 0);
  CHECK(answered > before);
  std::string text;
  CHECK(!wait_for_log(set.log("broker"), "dropped replica", 1000, text).empty());
}

TEST_CASE("broker: a replica of another index build is refused", "[broker]") {
  ReplicaSet set;
  set.add();
  DaemonProcess& other = set.add(kLevelsIndex, 1500);
  CHECK(!other.running());  // never accepted, so it never wrote its ready file
  std::string text;
  CHECK(
      !wait_for_log(set.replica_log(1), "refused by the broker.*serves build", 3000, text).empty());
  CHECK(!wait_for_log(set.log("broker"), "refused replica [0-9a-f]+: it serves build", 1000, text)
             .empty());
  Client client(set.endpoint(), 2000);
  const Reply info = client.info();
  REQUIRE(info.ok());
  const std::string build = info.body<pr::InfoResponse>()->build_id()->str();
  // Every request goes to the first replica: the refused one's build never answers.
  for (int i = 0; i < 10; ++i) {
    const Reply again = client.info();
    REQUIRE(again.ok());
    CHECK(again.body<pr::InfoResponse>()->build_id()->str() == build);
  }
  CHECK(read_text(set.replica_log(0)).find(build) != std::string::npos);
}

TEST_CASE("broker: --build-id admits only replicas of that build", "[broker]") {
  ReplicaSet pinned({"--build-id", "0123456789abcdef"});
  CHECK(!pinned.add(kTinyIndex, 1500).running());
  std::string text;
  CHECK(!wait_for_log(pinned.log("broker"),
                      "the set serves build 0123456789abcdef \\(--build-id\\)", 1000, text)
             .empty());
  Client probe(pinned.endpoint(), 1000);
  CHECK(probe.info().status() == pr::StatusCode::Unavailable);  // nobody serves
}

TEST_CASE("broker: hostile frames on either side get errors, and it keeps serving", "[broker]") {
  ReplicaSet set({"--queue-timeout-ms", "300"});
  // No replica yet: a request waits its turn, then gets Unavailable (bounded, never forever).
  {
    Client client(set.endpoint(), 3000);
    const auto t0 = Clock::now();
    const Reply none = client.info();
    CHECK(none.status() == pr::StatusCode::Unavailable);
    CHECK(none.error().find("no replica took the request") != std::string::npos);
    CHECK(Clock::now() - t0 < std::chrono::milliseconds(2000));
  }
  set.add();
  zmq::context_t context;
  // The clients' side: bytes that are no request, a message of many frames, an empty request.
  zmq::socket_t peer(context, zmq::socket_type::dealer);
  peer.set(zmq::sockopt::linger, 0);
  peer.set(zmq::sockopt::rcvtimeo, 3000);
  peer.connect(set.endpoint());
  peer.send(zmq::str_buffer(""), zmq::send_flags::sndmore);
  peer.send(zmq::str_buffer("this is no flatbuffer"), zmq::send_flags::none);
  zmq::message_t delimiter, body;
  REQUIRE(peer.recv(delimiter));
  REQUIRE(peer.recv(body));
  const Reply malformed =
      Reply::from_bytes({static_cast<const std::uint8_t*>(body.data()),
                         static_cast<const std::uint8_t*>(body.data()) + body.size()});
  CHECK(malformed.status() == pr::StatusCode::Malformed);
  for (int f = 0; f < 30; ++f) peer.send(zmq::str_buffer("x"), zmq::send_flags::sndmore);
  peer.send(zmq::str_buffer("x"), zmq::send_flags::none);

  // The replicas' side: garbage, a READY with capacity 0, READY of another protocol, frames of
  // a reply from a peer that never registered.
  zmq::socket_t fake(context, zmq::socket_type::dealer);
  fake.set(zmq::sockopt::linger, 0);
  fake.set(zmq::sockopt::rcvtimeo, 3000);
  fake.connect(set.broker->second_endpoint());
  const auto refusal_for = [&](const std::string& bytes) {
    fake.send(zmq::buffer(bytes), zmq::send_flags::none);
    zmq::message_t answer;
    if (!fake.recv(answer)) return std::string("(no answer)");
    return answer.to_string();
  };
  CHECK(refusal_for("garbage").rfind("PTB1Xunreadable control message", 0) == 0);
  CHECK(refusal_for(std::string("PTB1R\x01\x00\x00\x00"
                                "abc",
                                12))
            .find("capacity 0") != std::string::npos);
  CHECK(refusal_for(std::string("PTB1R\x09\x00\x01\x00"
                                "abc",
                                12))
            .find("protocol 9") != std::string::npos);
  CHECK(refusal_for("PTB1H") == "PTB1U");  // a heartbeat from no replica: register first
  fake.send(zmq::str_buffer("client"), zmq::send_flags::sndmore);
  fake.send(zmq::str_buffer("12345678"), zmq::send_flags::sndmore);
  fake.send(zmq::str_buffer("reply"), zmq::send_flags::none);

  Client client(set.endpoint(), 3000);
  REQUIRE(client.info().ok());
  pc::KnnOptions knn;
  CHECK(client.knn_frame({0, 10}, knn).ok());
  CHECK(set.broker->running());
}

TEST_CASE("broker: the client's retry gets past a replica that takes a request and never answers",
          "[broker]") {
  ReplicaSet set;
  set.add();
  // The set's build as the broker logged it: the build id and the section digest.
  std::string text;
  const std::smatch registered =
      wait_for_log(set.log("broker"), "registered: build ([0-9a-f]+/[0-9a-f]+),", 1000, text);
  REQUIRE(!registered.empty());
  const std::string build = registered[1].str();
  // A replica of the same build and capacity (two) that heartbeats and swallows every request.
  std::atomic<bool> stop{false};
  std::atomic<int> swallowed{0};
  std::thread black_hole([&] {
    zmq::context_t context;
    zmq::socket_t s(context, zmq::socket_type::dealer);
    s.set(zmq::sockopt::linger, 0);
    s.connect(set.broker->second_endpoint());
    s.send(zmq::buffer(std::string("PTB1R\x01\x00\x02\x00", 9) + build), zmq::send_flags::none);
    auto next_beat = Clock::now();
    while (!stop) {
      zmq::pollitem_t item{s.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(20));
      zmq::message_t frame;
      while (s.recv(frame, zmq::recv_flags::dontwait)) {
        if (frame.more()) {
          while (frame.more() && s.recv(frame)) {
          }
          ++swallowed;
        }
      }
      if (Clock::now() >= next_beat) {
        s.send(zmq::str_buffer("PTB1H"), zmq::send_flags::none);
        next_beat = Clock::now() + std::chrono::milliseconds(100);
      }
    }
  });
  CHECK(wait_for_count(set.log("broker"), "registered: build", 2, 3000) == 2);
  Client client(set.endpoint(), 2000);
  client.set_attempts(2);  // 1 s each
  pc::KnnOptions knn;
  int ok = 0;
  for (std::uint32_t i = 0; i < 6; ++i) ok += client.knn_frame({0, 10 + i}, knn).ok() ? 1 : 0;
  stop = true;
  black_hole.join();
  // Ties go to the replica used least recently, so the black hole gets the second request; its
  // retry goes to the replica with more room, the real one.
  CHECK(ok == 6);
  CHECK(swallowed >= 1);
  CHECK(client.retries() == static_cast<std::uint64_t>(swallowed.load()));
}

TEST_CASE("broker: with --replica-keys, only listed replicas register, over CURVE", "[broker]") {
  const std::string keys = posetree::test::make_temp_dir("broker-keys");
  const auto pair = [&](const std::string& name) {
    pc::CurveKeyFile k = pc::generate_curve_key_pair();
    REQUIRE(pc::write_curve_key_files(k, keys + "/" + name).empty());
    return k;
  };
  const pc::CurveKeyFile broker = pair("broker"), listed = pair("listed");
  pair("unlisted");
  std::ofstream(keys + "/replicas") << listed.public_key << "\n";
  ReplicaSet set(
      {"--curve-server-key", keys + "/broker.key", "--replica-keys", keys + "/replicas"});
  const std::string pub = keys + "/broker.pub";
  CHECK(set.add(kTinyIndex, 10000, {"--broker-public", pub, "--replica-key", keys + "/listed.key"})
            .running());
  CHECK(
      !set.add(kTinyIndex, 1000, {"--broker-public", pub, "--replica-key", keys + "/unlisted.key"})
           .running());
  CHECK(!set.add(kTinyIndex, 1000).running());  // plain: no handshake with a CURVE back end
  CHECK(wait_for_count(set.log("broker"), "registered: build", 1, 100) == 1);
  // --curve-server-key makes the clients' side CURVE as well (any client key: no list given).
  const pc::CurveKeyFile own = pc::generate_curve_key_pair();
  Client client(set.endpoint(), 3000,
                pc::CurveClientKeys{broker.public_key, own.public_key, own.secret_key});
  CHECK(client.info().ok());
  Client plain(set.endpoint(), 500);
  CHECK(plain.info().response() == nullptr);
}

TEST_CASE("broker: a client's share and the queue are bounded: Busy at once, Unavailable later",
          "[broker]") {
  ReplicaSet set(
      {"--max-in-flight-per-client", "2", "--max-queued", "3", "--queue-timeout-ms", "300"});
  zmq::context_t context;
  const auto info_request = [](std::uint64_t id) {
    flatbuffers::FlatBufferBuilder b;
    const auto body = pr::CreateInfoRequest(b).Union();
    b.Finish(pr::CreateRequest(b, id, 1, pr::RequestBody::InfoRequest, body, 5000),
             pr::kRequestIdentifier);
    return std::string(reinterpret_cast<const char*>(b.GetBufferPointer()), b.GetSize());
  };
  // Replies to one peer's requests, by id: their statuses.
  const auto send_all = [&](zmq::socket_t& s, std::uint64_t first, int n) {
    for (int i = 0; i < n; ++i) {
      s.send(zmq::str_buffer(""), zmq::send_flags::sndmore);
      s.send(zmq::buffer(info_request(first + static_cast<std::uint64_t>(i))),
             zmq::send_flags::none);
    }
  };
  const auto statuses = [](zmq::socket_t& s, int n) {
    std::map<std::uint64_t, pr::StatusCode> out;
    for (int i = 0; i < n; ++i) {
      zmq::message_t delimiter, body;
      if (!s.recv(delimiter) || !s.recv(body)) break;
      const Reply r =
          Reply::from_bytes({static_cast<const std::uint8_t*>(body.data()),
                             static_cast<const std::uint8_t*>(body.data()) + body.size()});
      if (r.response() != nullptr) out[r.response()->id()] = r.status();
    }
    return out;
  };
  zmq::socket_t a(context, zmq::socket_type::dealer), b(context, zmq::socket_type::dealer);
  for (zmq::socket_t* s : {&a, &b}) {
    s->set(zmq::sockopt::linger, 0);
    s->set(zmq::sockopt::rcvtimeo, 3000);
    s->connect(set.endpoint());
  }
  send_all(a, 1, 3);  // no replica: two wait, the third is beyond this client's share
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  send_all(b, 11, 2);  // one more fills the queue; the next finds it full
  const auto from_a = statuses(a, 3), from_b = statuses(b, 2);
  REQUIRE(from_a.size() == 3);
  REQUIRE(from_b.size() == 2);
  CHECK(from_a.at(1) == pr::StatusCode::Unavailable);
  CHECK(from_a.at(2) == pr::StatusCode::Unavailable);
  CHECK(from_a.at(3) == pr::StatusCode::Busy);
  CHECK(from_b.at(11) == pr::StatusCode::Unavailable);
  CHECK(from_b.at(12) == pr::StatusCode::Busy);
}

TEST_CASE("broker: what a silent replica had goes to another once it is dropped", "[broker]") {
  ReplicaSet set;
  DaemonProcess& silent = set.add();
  set.add();
  Client client(set.endpoint(), 4000);  // one attempt: the broker alone must save the request
  pc::KnnOptions knn;
  REQUIRE(client.knn_frame({0, 1}, knn).ok());
  silent.signal(SIGSTOP);
  // Sequential requests alternate, so one of these two goes to the stopped replica.
  const bool first = client.knn_frame({0, 2}, knn).ok();
  const bool second = client.knn_frame({0, 3}, knn).ok();
  silent.signal(SIGCONT);
  CHECK(first);
  CHECK(second);
  CHECK(client.retries() == 0);
  std::string text;
  CHECK(!wait_for_log(set.log("broker"), "no heartbeat for [0-9]+ ms \\(1 left, 1 requests sent",
                      1000, text)
             .empty());
}
