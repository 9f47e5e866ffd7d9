// bench-transport: the floor under posetreed's latency on this machine: a bare ZeroMQ ROUTER
// that echoes each message from another thread, asked by one DEALER client over the same
// transport, with no FlatBuffers and no handler (not a test).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <zmq.hpp>

namespace {

// Answers every message on `router` with the same bytes until a zero-length message comes,
// after spinning `delay_us` (standing in for a handler's time, e.g. KNN's).
void echo(zmq::socket_t& router, double delay_us) {
  for (;;) {
    zmq::message_t identity, empty, body;
    if (!router.recv(identity) || !router.recv(empty) || !router.recv(body)) return;
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double, std::micro>(delay_us);
    while (std::chrono::steady_clock::now() < until) {
    }
    const bool stop = body.size() == 0;
    router.send(identity, zmq::send_flags::sndmore);
    router.send(empty, zmq::send_flags::sndmore);
    router.send(body, zmq::send_flags::none);
    if (stop) return;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string endpoint = "tcp://127.0.0.1:*";
  std::vector<std::size_t> sizes = {64, 1024, 262144};
  int requests = 20000;
  double delay_us = 0;
  CLI::App app{"bench-transport: round trips of a bare ZeroMQ echo (the latency floor)"};
  app.add_option("--bind", endpoint, "Where the echo binds (tcp://127.0.0.1:*, ipc://...)")
      ->capture_default_str();
  app.add_option("--sizes", sizes, "Reply sizes in bytes")->delimiter(',')->capture_default_str();
  app.add_option("--requests", requests, "Round trips per size")->check(CLI::Range(1, 10000000));
  app.add_option("--delay-us", delay_us, "The echo's busy time per message")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  zmq::context_t context(1);
  zmq::socket_t router(context, zmq::socket_type::router);
  router.bind(endpoint);
  const std::string bound = router.get(zmq::sockopt::last_endpoint);
  std::thread server([&router, delay_us] { echo(router, delay_us); });
  zmq::socket_t dealer(context, zmq::socket_type::dealer);
  dealer.connect(bound);
  std::printf("echo on %s, %d round trips per size, %.0f us busy per echo\n", bound.c_str(),
              requests, delay_us);
  for (const std::size_t size : sizes) {
    const std::vector<char> payload(std::max<std::size_t>(size, 1), 'x');
    std::vector<double> us;
    us.reserve(static_cast<std::size_t>(requests));
    for (int r = 0; r < requests + 100; ++r) {  // the first 100 warm up
      const auto start = std::chrono::steady_clock::now();
      dealer.send(zmq::message_t(), zmq::send_flags::sndmore);
      dealer.send(zmq::buffer(payload), zmq::send_flags::none);
      zmq::message_t empty, reply;
      if (!dealer.recv(empty) || !dealer.recv(reply)) return 1;
      const double t =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count();
      if (r >= 100) us.push_back(t);
    }
    std::sort(us.begin(), us.end());
    const auto at = [&](double q) {
      return us[std::min(us.size() - 1,
                         static_cast<std::size_t>(q * static_cast<double>(us.size())))];
    };
    std::printf("%8zu B  p50 %7.1f us  p99 %7.1f us  p99.9 %7.1f us\n", size, at(0.5), at(0.99),
                at(0.999));
  }
  dealer.send(zmq::message_t(), zmq::send_flags::sndmore);
  dealer.send(zmq::message_t(), zmq::send_flags::none);  // stops the echo
  zmq::message_t empty, reply;
  (void)dealer.recv(empty);
  (void)dealer.recv(reply);
  server.join();
  return 0;
}
