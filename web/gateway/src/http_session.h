// One HTTP connection: serves the viewer's static files, or hands a WebSocket upgrade on /ws to
// a WebSocketSession.
#pragma once

#include <memory>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>

#include "gateway_config.h"

namespace posetree::web {

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(boost::asio::ip::tcp::socket socket, GatewayConfig& config);
  void start() { read(); }

 private:
  void read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  template <class Response>
  void write(Response response);

  boost::beast::tcp_stream stream_;
  GatewayConfig& config_;
  boost::beast::flat_buffer buffer_;
  boost::beast::http::request<boost::beast::http::string_body> request_;
};

}  // namespace posetree::web
