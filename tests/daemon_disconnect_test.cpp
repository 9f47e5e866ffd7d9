// posetreed's disconnect of clients that leave their replies unread (issue 18): a CURVE client
// loses its connection and its key for a while, a plain client from another machine (or a local
// process on ipc://) its connection and its address; a plain client over TCP loopback, and every
// client that reads, keep theirs.
#include <ifaddrs.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "daemon_process.h"
#include "network_test_support.h"
#include "posetree/client/client.h"
#include "posetree/client/curve_keys.h"
#include "raw_peer.h"
#include "test_support.h"

namespace {

namespace pr = posetree::protocol;
namespace pc = posetree::client;
using namespace posetree::test::network;
using pc::Client;
using posetree::test::DaemonProcess;
using posetree::test::RawPeer;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

std::string temp_dir() {
  return posetree::test::make_temp_dir("daemon-disconnect");
}

// An IPv4 address of this machine outside loopback (a client connecting to it comes from it, as
// another machine's would come from its own), or "" when there is none.
std::string non_loopback_address() {
  ifaddrs* all = nullptr;
  if (getifaddrs(&all) != 0) return {};
  std::string found;
  for (const ifaddrs* a = all; a != nullptr && found.empty(); a = a->ifa_next) {
    if (a->ifa_addr == nullptr || a->ifa_addr->sa_family != AF_INET) continue;
    char host[NI_MAXHOST];
    if (getnameinfo(a->ifa_addr, sizeof(sockaddr_in), host, sizeof host, nullptr, 0,
                    NI_NUMERICHOST) == 0 &&
        std::string(host).rfind("127.", 0) != 0)
      found = host;
  }
  freeifaddrs(all);
  return found;
}

// Sends `peer` 300 Info requests 5 ms apart (1.5 s), asking `reader` for Info every 20th.
void send_without_reading(RawPeer& peer, Client* reader) {
  for (int i = 0; i < 300; ++i) {
    peer.send(info_request(100 + i));
    if (reader != nullptr && i % 20 == 0) REQUIRE(reader->info().ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

const std::vector<std::string> kLimits = {"--disconnect-unread-after", "0.5", "--ban-seconds", "30",
                                          "--max-queued-replies",      "4"};

}  // namespace

TEST_CASE(
    "a keyed client that leaves its replies unread is disconnected and its key refused for a "
    "while, and neither a reading client nor a plain one is") {
  REQUIRE(pc::curve_available());
  const std::string dir = temp_dir();
  const pc::CurveKeyFile server = make_keys(dir + "/server");
  const pc::CurveKeyFile alice = make_keys(dir + "/alice");
  const pc::CurveKeyFile mallory = make_keys(dir + "/mallory");
  const std::string authorized = dir + "/authorized";
  std::ofstream(authorized) << alice.public_key << "\n" << mallory.public_key << "\n";
  const std::vector<std::string>& limits = kLimits;
  std::vector<std::string> keyed = {
      "--bind",  "tcp://0.0.0.0:*", "--curve-server-key", dir + "/server.key", "--authorized-keys",
      authorized};
  keyed.insert(keyed.end(), limits.begin(), limits.end());
  DaemonProcess daemon(kTinyIndex, dir + "/unread.log", 2, keyed);
  REQUIRE(daemon.running());
  const std::string endpoint = loopback_endpoint(daemon);
  Client reader(endpoint, 3000, client_keys(server, alice));
  REQUIRE(reader.info().ok());
  const pc::CurveClientKeys mallory_keys = client_keys(server, mallory);
  {
    RawPeer never_reads(endpoint, 1, &mallory_keys);
    // 1.5 s of requests, one each 5 ms, while the reader keeps reading its own.
    for (int i = 0; i < 300; ++i) {
      never_reads.send(info_request(100 + i));
      if (i % 20 == 0) REQUIRE(reader.info().ok());
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const pr::StatsResponse* s = stats_of(reader.stats());
    CHECK(s->disconnected_peers() == 1);
    CHECK(s->dropped_replies() > 0);
  }
  // Mallory's key is refused at its next handshakes; the reader is answered as before.
  Client again(endpoint, 700, client_keys(server, mallory));
  CHECK(again.info().response() == nullptr);
  const pr::StatsResponse* after = stats_of(reader.stats());
  CHECK(after->refused_auth() >= 1);
  CHECK(after->disconnected_peers() == 1);
  CHECK(read_text(dir + "/unread.log").find("disconnected client key " + mallory.public_key) !=
        std::string::npos);
  CHECK(daemon.stop() == 0);

  // A ban shorter than a second would let the client straight back in.
  DaemonProcess zero_ban(kTinyIndex, dir + "/zero.log", 1, {"--ban-seconds", "0"});
  CHECK_FALSE(zero_ban.running());
  CHECK(read_text(dir + "/zero.log").find("--ban-seconds") != std::string::npos);

  // Without a key a local client would come back as another: it is only dropped.
  DaemonProcess plain(kTinyIndex, dir + "/plain.log", 2, limits);
  REQUIRE(plain.running());
  Client plain_reader(plain.endpoint(), 3000);
  RawPeer plain_never_reads(plain.endpoint(), 1);
  for (int i = 0; i < 300; ++i) {
    plain_never_reads.send(info_request(100 + i));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const pr::StatsResponse* p = stats_of(plain_reader.stats());
  CHECK(p->dropped_replies() > 0);
  CHECK(p->disconnected_peers() == 0);
  CHECK(p->connections() >= 2);
  CHECK(plain.stop() == 0);
}

TEST_CASE(
    "plain clients from another machine that leave their replies unread are disconnected, each "
    "connection, and their address refused for a while, while a local client is answered") {
  const std::string address = non_loopback_address();
  if (address.empty()) {
    WARN("this machine has no address beyond loopback: nothing to test");
    return;
  }
  const std::string dir = temp_dir();
  std::vector<std::string> args = {"--bind", "tcp://0.0.0.0:*", "--insecure"};
  args.insert(args.end(), kLimits.begin(), kLimits.end());
  DaemonProcess daemon(kTinyIndex, dir + "/address.log", 2, args);
  REQUIRE(daemon.running());
  Client reader(loopback_endpoint(daemon), 3000);
  REQUIRE(reader.info().ok());
  const std::string remote = endpoint_at(daemon, address);
  {
    // Two connections from the one address: each is shut down, the address banned once.
    RawPeer first(remote, 1);
    RawPeer second(remote, 1);
    std::thread other([&] { send_without_reading(second, nullptr); });
    send_without_reading(first, &reader);
    other.join();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const pr::StatsResponse* s = stats_of(reader.stats());
    CHECK(s->disconnected_peers() == 2);
    CHECK(s->dropped_replies() > 0);
  }
  // The address is refused at its next handshakes; loopback, old and new, is answered.
  Client again(remote, 700);
  CHECK(again.info().response() == nullptr);
  Client newcomer(loopback_endpoint(daemon), 3000);
  CHECK(newcomer.info().ok());
  const pr::StatsResponse* after = stats_of(reader.stats());
  CHECK(after->refused_auth() >= 1);
  CHECK(after->disconnected_peers() == 2);
  const std::string log = read_text(dir + "/address.log");
  CHECK(log.find("disconnected client address " + address + ":") != std::string::npos);
  CHECK(log.find("disconnected client address", log.find("disconnected client address") + 1) ==
        std::string::npos);  // one line for the address, not one a connection
  CHECK(daemon.stop() == 0);
}

TEST_CASE(
    "a local process on ipc:// that leaves its replies unread is disconnected and refused for a "
    "while, and another process is let in") {
  const std::string dir = temp_dir();
  const std::string endpoint = "ipc://" + dir + "/posetreed.sock";
  std::vector<std::string> args = {"--bind", endpoint};
  args.insert(args.end(), kLimits.begin(), kLimits.end());
  DaemonProcess daemon(kTinyIndex, dir + "/ipc.log", 2, args);
  REQUIRE(daemon.running());
  Client reader(endpoint, 3000);
  REQUIRE(reader.info().ok());
  {
    RawPeer never_reads(endpoint, 1);
    send_without_reading(never_reads, &reader);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    CHECK(stats_of(reader.stats())->disconnected_peers() == 1);
  }
  // This process is refused at its next handshakes (its reader, connected before, is answered);
  // another process is not.
  Client again(endpoint, 700);
  CHECK(again.info().response() == nullptr);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    Client other(endpoint, 3000);
    _exit(other.info().ok() ? 0 : 1);
  }
  int status = -1;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK((WIFEXITED(status) && WEXITSTATUS(status) == 0));
  const pr::StatsResponse* after = stats_of(reader.stats());
  CHECK(after->refused_auth() >= 1);
  CHECK(after->disconnected_peers() == 1);
  CHECK(read_text(dir + "/ipc.log")
            .find("disconnected client address localhost:" + std::to_string(getuid()) + ":") !=
        std::string::npos);
  CHECK(daemon.stop() == 0);
}
