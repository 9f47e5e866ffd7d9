// One browser's WebSocket: binary frames are checked and relayed to posetreed on two lanes (slow
// requests, Recluster and raw windows, do not hold up the others); replies go back as they come.
#pragma once

#include <deque>
#include <memory>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "daemon_relay.h"
#include "gateway_config.h"

namespace posetree::web {

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(boost::asio::ip::tcp::socket socket, GatewayConfig& config);
  ~WebSocketSession();
  void start(boost::beast::http::request<boost::beast::http::string_body> upgrade);

 private:
  void read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void send(Frame frame);  // on the session's executor
  void write_next();
  std::function<void(Frame)> reply_sink();

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  GatewayConfig& config_;
  boost::beast::flat_buffer buffer_;
  std::deque<Frame> outbox_;
  std::unique_ptr<DaemonRelay> fast_;
  std::unique_ptr<DaemonRelay> slow_;
};

}  // namespace posetree::web
