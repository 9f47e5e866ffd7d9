#include "http_session.h"

#include <chrono>

#include <boost/beast/websocket.hpp>

#include "static_files.h"
#include "websocket_session.h"

namespace posetree::web {

namespace beast = boost::beast;
namespace http = beast::http;

HttpSession::HttpSession(boost::asio::ip::tcp::socket socket, GatewayConfig& config)
    : stream_(std::move(socket)), config_(config) {}

void HttpSession::read() {
  request_ = {};
  stream_.expires_after(std::chrono::seconds(30));
  http::async_read(stream_, buffer_, request_,
                   beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
}

template <class Response>
void HttpSession::write(Response response) {
  auto shared = std::make_shared<Response>(std::move(response));
  http::async_write(
      stream_, *shared, [self = shared_from_this(), shared](beast::error_code ec, std::size_t) {
        if (ec || shared->need_eof()) {
          beast::error_code ignored;
          self->stream_.socket().shutdown(boost::asio::ip::tcp::socket::shutdown_send, ignored);
          return;
        }
        self->read();
      });
}

namespace {

http::response<http::string_body> text_response(unsigned version, bool keep_alive,
                                                http::status status, std::string text) {
  http::response<http::string_body> r{status, version};
  r.set(http::field::content_type, "text/plain; charset=utf-8");
  r.keep_alive(keep_alive);
  r.body() = std::move(text);
  r.prepare_payload();
  return r;
}

}  // namespace

void HttpSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) return;  // closed, timed out or not HTTP
  const unsigned version = request_.version();
  const bool keep_alive = request_.keep_alive();
  if (beast::websocket::is_upgrade(request_)) {
    if (request_.target() != "/ws")
      return write(text_response(version, false, http::status::not_found,
                                 "the viewer's WebSocket is /ws\n"));
    if (config_.sessions.load() >= config_.max_sessions)
      return write(text_response(version, false, http::status::service_unavailable,
                                 "too many viewer connections\n"));
    stream_.expires_never();
    std::make_shared<WebSocketSession>(stream_.release_socket(), config_)
        ->start(std::move(request_));
    return;
  }
  if (request_.method() != http::verb::get && request_.method() != http::verb::head)
    return write(text_response(version, keep_alive, http::status::method_not_allowed,
                               "only GET and HEAD\n"));
  const std::string target(request_.target());
  const auto file = resolve_static(config_.static_dir, target);
  http::file_body::value_type body;
  beast::error_code open_error;
  if (file) body.open(file->c_str(), beast::file_mode::scan, open_error);
  if (!file || open_error)
    return write(
        text_response(version, keep_alive, http::status::not_found, "not found: " + target + "\n"));
  const auto size = body.size();
  if (request_.method() == http::verb::head) {
    http::response<http::empty_body> r{http::status::ok, version};
    r.set(http::field::content_type, mime_type(*file));
    r.content_length(size);
    r.keep_alive(keep_alive);
    return write(std::move(r));
  }
  http::response<http::file_body> r{std::piecewise_construct, std::make_tuple(std::move(body)),
                                    std::make_tuple(http::status::ok, version)};
  r.set(http::field::content_type, mime_type(*file));
  r.set(http::field::cache_control, "no-cache");
  r.content_length(size);
  r.keep_alive(keep_alive);
  write(std::move(r));
}

}  // namespace posetree::web
