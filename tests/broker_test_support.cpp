#include "broker_test_support.h"

#include <chrono>
#include <functional>
#include <thread>

#include <catch2/catch.hpp>

#include "network_test_support.h"
#include "test_support.h"

namespace posetree::test {
namespace {

namespace pr = protocol;
namespace pc = client;
using Clock = std::chrono::steady_clock;
using network::read_text;

}  // namespace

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

ReplicaSet::ReplicaSet(std::vector<std::string> broker_args) : dir(make_temp_dir("broker")) {
  broker_args.insert(broker_args.end(),
                     {"--bind", "tcp://127.0.0.1:*", "--backend", "tcp://127.0.0.1:*"});
  broker = std::make_unique<DaemonProcess>(POSETREE_BROKER_PATH, broker_args, log("broker"));
  REQUIRE(broker->running());
  REQUIRE(!broker->second_endpoint().empty());
}

DaemonProcess& ReplicaSet::add(const std::string& index, int wait_ms,
                               const std::vector<std::string>& extra) {
  const std::string name = "replica" + std::to_string(replicas.size());
  std::vector<std::string> args = {"--index", index,          "--threads",
                                   "1",       "--replica-of", broker->second_endpoint()};
  args.insert(args.end(), extra.begin(), extra.end());
  replicas.push_back(std::make_unique<DaemonProcess>(POSETREED_PATH, args, log(name), wait_ms));
  return *replicas.back();
}

Matches matches_of(const pc::Reply& reply) {
  Matches out;
  if (!reply.ok()) return out;
  for (const auto* m : *reply.body<pr::KnnResponse>()->matches())
    out.emplace_back(m->clip(), m->frame(), m->distance());
  return out;
}

std::uint64_t knn_served(const pc::Reply& stats) {
  REQUIRE(stats.ok());
  for (const auto* t : *stats.body<pr::StatsResponse>()->requests())
    if (t->type()->str() == "knn") return t->served();
  return 0;
}

// The same calls to both clients (so the same request ids): every reply but Stats byte for byte.
void require_same_answers(pc::Client& direct, pc::Client& brokered) {
  pc::KnnOptions knn;
  knn.k = 7;
  pc::KnnOptions exact = knn;
  exact.exact = true;
  pc::ReclusterOptions recluster;
  const std::vector<pr::FrameRef> motions = {pr::FrameRef(0, 10), pr::FrameRef(1, 20),
                                             pr::FrameRef(2, 30), pr::FrameRef(0, 200)};
  const std::vector<std::function<pc::Reply(pc::Client&)>> calls = {
      [](pc::Client& c) { return c.info(); },
      [](pc::Client& c) { return c.tree(); },
      [](pc::Client& c) { return c.center(3); },
      [](pc::Client& c) {
        return c.region({1, 2});
      },
      [&](pc::Client& c) { return c.knn_frame(pr::FrameRef(0, 40), knn); },
      [&](pc::Client& c) { return c.knn_frame(pr::FrameRef(1, 100), exact); },
      [&](pc::Client& c) { return c.knn_frame(pr::FrameRef(2, 5), knn); },
      [&](pc::Client& c) { return c.poses(motions); },
      [](pc::Client& c) { return c.clip(1, 10, 50); },
      [&](pc::Client& c) { return c.recluster_motions(motions, recluster); },
      [](pc::Client& c) { return c.center(1 << 30); },  // an error, relayed alike
  };
  for (std::size_t i = 0; i < calls.size(); ++i) {
    INFO("call " << i);
    const pc::Reply a = calls[i](direct);
    const pc::Reply b = calls[i](brokered);
    REQUIRE(a.response() != nullptr);
    REQUIRE(b.response() != nullptr);
    CHECK(a.bytes() == b.bytes());
  }
}

}  // namespace posetree::test
