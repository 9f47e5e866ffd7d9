// posetreed replicas behind posetree-broker (issue 22), when things go wrong: a replica killed
// under load without a failed request, hostile frames on both of the broker's sides, a replica
// that takes a request and never answers, a client's bounded share, and a silent replica's
// requests handed to another.
#include <signal.h>

#include <atomic>
#include <chrono>
#include <map>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "broker_test_support.h"
#include "daemon_process.h"
#include "posetree/client/client.h"

namespace {

namespace pr = posetree::protocol;
namespace pc = posetree::client;
using Clock = std::chrono::steady_clock;
using pc::Client;
using pc::Reply;
using posetree::test::DaemonProcess;
using posetree::test::Matches;
using posetree::test::matches_of;
using posetree::test::ReplicaSet;
using posetree::test::wait_for_count;
using posetree::test::wait_for_log;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

}  // namespace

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
