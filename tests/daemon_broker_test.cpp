// posetreed replicas behind posetree-broker (issue 22), who may serve: registration and answers
// equal to one daemon's, a replica dropped within a second of its last heartbeat and back when
// it beats again, replicas of another build refused, and --replica-keys over CURVE (failures
// under load and hostile frames: daemon_broker_failover_test).
#include <signal.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "broker_test_support.h"
#include "daemon_process.h"
#include "network_test_support.h"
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
using posetree::test::knn_served;
using posetree::test::ReplicaSet;
using posetree::test::require_same_answers;
using posetree::test::wait_for_count;
using posetree::test::wait_for_log;
using posetree::test::network::read_text;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;
constexpr const char* kLevelsIndex = POSETREE_LEVELS_TEST_INDEX;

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
