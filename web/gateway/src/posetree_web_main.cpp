// posetree-web: the viewer's gateway. Serves the static viewer and relays its FlatBuffers
// requests from a WebSocket (/ws) to posetreed, checked against the daemon's limits first.
#include <fstream>
#include <memory>
#include <string>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>

#include "daemon_relay.h"
#include "gateway_config.h"
#include "http_session.h"
#include "posetree/protocol/protocol.h"

namespace {

namespace net = boost::asio;
using tcp = net::ip::tcp;

void accept_next(tcp::acceptor& acceptor, posetree::web::GatewayConfig& config) {
  acceptor.async_accept([&acceptor, &config](boost::system::error_code ec, tcp::socket socket) {
    if (ec) return;  // the acceptor closed: stopping
    // Without Nagle: a small reply's last segment waited for the browser's delayed ACK (Info's
    // round trip took 44 ms instead of 1).
    boost::system::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);
    std::make_shared<posetree::web::HttpSession>(std::move(socket), config)->start();
    accept_next(acceptor, config);
  });
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"posetree-web: serves the viewer and relays it to posetreed"};
  posetree::web::GatewayConfig config;
  config.endpoint = posetree::protocol::kDefaultEndpoint;
  std::string listen = "127.0.0.1:8730";
  std::string static_dir;
  std::string ready_file;
  app.add_option("--connect", config.endpoint, "posetreed's endpoint")->capture_default_str();
  app.add_option("--listen", listen, "HOST:PORT to serve on (port 0: any free one)")
      ->capture_default_str();
  app.add_option("--static", static_dir, "The viewer's built files (build/web/viewer/dist)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--timeout-ms", config.timeout_ms, "How long a request waits for the daemon")
      ->capture_default_str()
      ->check(CLI::Range(1, 600000));
  app.add_option("--max-sessions", config.max_sessions, "Viewer connections at once")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--ready-file", ready_file, "Written with the viewer's URL once listening");
  CLI11_PARSE(app, argc, argv);
  config.static_dir = static_dir;

  const auto colon = listen.rfind(':');
  boost::system::error_code ec;
  const auto address = net::ip::make_address(listen.substr(0, colon), ec);
  if (colon == std::string::npos || ec) {
    spdlog::error("--listen {}: expected HOST:PORT with a numeric address", listen);
    return 1;
  }
  int port = -1;
  try {
    port = std::stoi(listen.substr(colon + 1));
  } catch (const std::exception&) {
  }
  if (port < 0 || port > 65535) {
    spdlog::error("--listen {}: bad port", listen);
    return 1;
  }
  if (!address.is_loopback())
    spdlog::warn("listening on {}, not loopback: anyone who reaches it can query the daemon",
                 address.to_string());

  config.limits.set(posetree::web::fetch_limits(config.endpoint, 2000));
  if (!config.limits.get().from_daemon)
    spdlog::warn("no Info from {} yet; checking against the daemon's default limits",
                 config.endpoint);

  net::io_context io(1);
  tcp::acceptor acceptor(io);
  const tcp::endpoint where(address, static_cast<unsigned short>(port));
  acceptor.open(where.protocol(), ec);
  if (!ec) acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(where, ec);
  if (!ec) acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    spdlog::error("cannot listen on {}: {}", listen, ec.message());
    return 1;
  }
  const std::string url = "http://" + address.to_string() + ":" +
                          std::to_string(acceptor.local_endpoint().port()) + "/";
  spdlog::info("viewer at {} (daemon {})", url, config.endpoint);
  if (!ready_file.empty()) std::ofstream(ready_file) << url << "\n";

  net::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  accept_next(acceptor, config);
  io.run();
  spdlog::info("stopped");
  return 0;
}
