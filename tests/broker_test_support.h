// What the broker's tests share: a broker with replicas on free loopback ports, waits for lines
// in their logs, and the check that brokered answers equal one daemon's.
#pragma once

#include <cstdint>
#include <memory>
#include <regex>
#include <string>
#include <tuple>
#include <vector>

#include "daemon_process.h"
#include "posetree/client/client.h"

namespace posetree::test {

// Waits up to `ms` for `pattern` to appear in the file; returns the first match (empty: none).
std::smatch wait_for_log(const std::string& path, const std::string& pattern, int ms,
                         std::string& text);

int count_of(const std::string& text, const std::string& needle);

// Waits up to `ms` for `needle` to appear `n` times in the file; returns how often it did.
int wait_for_count(const std::string& path, const std::string& needle, int n, int ms);

// A broker on free loopback ports, and replicas of an index registered with it.
struct ReplicaSet {
  std::string dir;
  std::unique_ptr<DaemonProcess> broker;
  std::vector<std::unique_ptr<DaemonProcess>> replicas;

  explicit ReplicaSet(std::vector<std::string> broker_args = {});
  std::string log(const std::string& name) const { return dir + "/" + name + ".log"; }
  std::string replica_log(std::size_t r) const { return log("replica" + std::to_string(r)); }
  DaemonProcess& add(const std::string& index = POSETREE_DAEMON_TEST_INDEX, int wait_ms = 10000,
                     const std::vector<std::string>& extra = {});
  const std::string& endpoint() const { return broker->endpoint(); }
};

using Matches = std::vector<std::tuple<std::uint32_t, std::uint32_t, float>>;

Matches matches_of(const client::Reply& reply);

// How many KNN requests a Stats reply says were served.
std::uint64_t knn_served(const client::Reply& stats);

// The same calls to both clients (so the same request ids): every reply but Stats byte for byte.
void require_same_answers(client::Client& direct, client::Client& brokered);

}  // namespace posetree::test
