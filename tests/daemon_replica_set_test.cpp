// The broker's parts without sockets: the replicas' control frames (what a hostile peer may send
// instead) and the replica set's registration and choice of replica.
#include <chrono>
#include <string>

#include <catch2/catch.hpp>

#include "replica_protocol.h"
#include "replica_set.h"

namespace {

namespace rp = posetree::daemon::replica;
using posetree::broker::ReplicaSet;
using Clock = std::chrono::steady_clock;

rp::Control ready(const std::string& build, std::uint16_t capacity = 2,
                  std::uint16_t protocol = 1) {
  return {rp::Command::kReady, protocol, capacity, build};
}

std::string decode_error(const std::string& bytes) {
  const auto decoded = rp::decode(bytes.data(), bytes.size());
  return decoded ? std::string() : decoded.error().message;
}

}  // namespace

TEST_CASE("replica control frames round-trip and refuse what is malformed", "[broker]") {
  const std::string bytes = rp::encode(ready("382ed5cf83dcefb7/65a8e20c23bef362", 3, 1));
  CHECK(bytes.size() == 5 + 4 + 33);
  const auto back = rp::decode(bytes.data(), bytes.size());
  REQUIRE(back);
  CHECK(back.value().command == rp::Command::kReady);
  CHECK(back.value().protocol == 1);
  CHECK(back.value().capacity == 3);
  CHECK(back.value().text == "382ed5cf83dcefb7/65a8e20c23bef362");
  const std::string refused = rp::encode({rp::Command::kRefused, 0, 0, "another build"});
  const auto why = rp::decode(refused.data(), refused.size());
  REQUIRE(why);
  CHECK(why.value().text == "another build");
  CHECK(rp::encode({rp::Command::kHeartbeat, 0, 0, {}}) == "PTB1H");

  CHECK(decode_error("PTB1").find("without the PTB1 magic") != std::string::npos);
  CHECK(decode_error("XTB1H").find("without the PTB1 magic") != std::string::npos);
  CHECK(decode_error("PTB1Z").find("unknown command byte 90") != std::string::npos);
  CHECK(decode_error("PTB1H!").find("expected none") != std::string::npos);
  CHECK(decode_error(std::string("PTB1R\x01\x00\x02\x00", 9)).find("expected 5..68") !=
        std::string::npos);  // no build id
  CHECK(decode_error(std::string("PTB1R\x01\x00\x02\x00", 9) + std::string(65, 'a'))
            .find("expected 5..68") != std::string::npos);
  CHECK(decode_error(std::string("PTB1R\x01\x00\x00\x00x", 10)) == "READY: capacity 0");
  CHECK(decode_error(std::string("PTB1R\x01\x00\x01\x00\x07", 10)).find("not printable") !=
        std::string::npos);
  CHECK(decode_error("PTB1X" + std::string(513, 'a')).find("over 512") != std::string::npos);
}

TEST_CASE("the replica set admits one build and gives work to the replica with most room",
          "[broker]") {
  const auto now = Clock::now();
  ReplicaSet set("", std::chrono::milliseconds(750));
  CHECK(set.admit("a", ready("B1/d1", 2), now).empty());
  CHECK(set.admit("b", ready("B1/d1", 3), now).empty());
  CHECK(set.admit("c", ready("B1/d2", 3), now).find("the set serves build B1/d1") !=
        std::string::npos);
  CHECK(set.admit("c", ready("B1/d1", 1, 2), now).find("protocol 2") != std::string::npos);
  CHECK(set.replicas().size() == 2);
  CHECK(set.build() == "B1/d1");

  // Most room first (b: 3), then equal room goes to the one used least recently.
  ReplicaSet::Replica* first = set.pick();
  REQUIRE(first != nullptr);
  CHECK(first->id == "b");
  set.started(*first, now);  // b: 2 of 3 left, a: 2 of 2
  ReplicaSet::Replica* second = set.pick();
  REQUIRE(second != nullptr);
  CHECK(second->id == "a");  // never used, b was
  set.started(*second, now + std::chrono::milliseconds(1));
  CHECK(set.pick()->id == "b");  // b used earlier
  set.started(*set.pick(), now + std::chrono::milliseconds(2));
  set.started(*set.pick(), now + std::chrono::milliseconds(3));
  set.started(*set.pick(), now + std::chrono::milliseconds(4));
  CHECK(set.pick() == nullptr);  // 3 + 2 in flight: every replica full
  set.finished("a");
  CHECK(set.pick()->id == "a");

  // Silence past the expiry drops a replica; the last one gone, a new build may come.
  CHECK(set.heard("a", now + std::chrono::milliseconds(500)));
  CHECK(set.expire(now + std::chrono::milliseconds(800)) == std::vector<std::string>{"b"});
  CHECK(set.admit("a", ready("B2/d9"), now).empty());  // the only one may change build
  CHECK(set.build() == "B2/d9");
  CHECK(set.remove("a"));
  CHECK(set.admit("z", ready("B3/d0"), now).empty());
  CHECK(set.build() == "B3/d0");
}

TEST_CASE("a set pinned by --build-id takes it whole or by its build id alone", "[broker]") {
  const auto now = Clock::now();
  ReplicaSet by_id("B1", std::chrono::milliseconds(750));
  CHECK(by_id.admit("x", ready("B2/d1"), now).find("(--build-id)") != std::string::npos);
  CHECK(by_id.admit("a", ready("B1/d1"), now).empty());
  // The first match completes the pin: a file of the same poses with other sections is refused.
  CHECK(by_id.admit("b", ready("B1/d2"), now).find("the set serves build B1/d1") !=
        std::string::npos);
  CHECK(by_id.remove("a"));
  CHECK(by_id.build() == "B1");
  CHECK(by_id.admit("b", ready("B1/d2"), now).empty());
  ReplicaSet whole("B1/d1", std::chrono::milliseconds(750));
  CHECK(!whole.admit("a", ready("B1/d2"), now).empty());
  CHECK(whole.admit("a", ready("B1/d1"), now).empty());
}
