#include "websocket_session.h"

#include <spdlog/spdlog.h>

#include "error_reply.h"
#include "request_check.h"

namespace posetree::web {

namespace beast = boost::beast;
namespace websocket = beast::websocket;

WebSocketSession::WebSocketSession(boost::asio::ip::tcp::socket socket, GatewayConfig& config)
    : ws_(std::move(socket)), config_(config) {
  ++config_.sessions;
}

WebSocketSession::~WebSocketSession() {
  --config_.sessions;
}

std::function<void(Frame)> WebSocketSession::reply_sink() {
  std::weak_ptr<WebSocketSession> weak = weak_from_this();
  return [weak](Frame frame) {
    if (auto self = weak.lock())
      boost::asio::post(self->ws_.get_executor(),
                        [self, f = std::move(frame)]() mutable { self->send(std::move(f)); });
  };
}

void WebSocketSession::start(beast::http::request<beast::http::string_body> upgrade) {
  fast_ = std::make_unique<DaemonRelay>(config_.endpoint, config_.timeout_ms, config_.limits,
                                        reply_sink());
  slow_ = std::make_unique<DaemonRelay>(config_.endpoint, config_.timeout_ms, config_.limits,
                                        reply_sink());
  ws_.binary(true);
  // Frames up to the daemon's drop threshold are read and answered (Oversized above its limit);
  // a larger one closes the socket with 1009 "message too big".
  ws_.read_message_max(config_.max_frame_bytes);
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  ws_.async_accept(upgrade, [self = shared_from_this()](beast::error_code ec) {
    if (ec) {
      spdlog::warn("websocket accept: {}", ec.message());
      return;
    }
    self->read();
  });
}

void WebSocketSession::read() {
  ws_.async_read(buffer_,
                 beast::bind_front_handler(&WebSocketSession::on_read, shared_from_this()));
}

void WebSocketSession::on_read(beast::error_code ec, std::size_t) {
  if (ec == websocket::error::buffer_overflow) {
    spdlog::warn("websocket: a frame above {} bytes, closing with 1009", config_.max_frame_bytes);
    return;
  }
  if (ec) return;  // closed or broken: the relays stop with the session
  const auto* data = static_cast<const std::uint8_t*>(buffer_.data().data());
  const std::size_t size = buffer_.size();
  if (!ws_.got_binary()) {
    send(error_reply(0, protocol::StatusCode::Malformed,
                     "gateway: a text frame; requests are binary FlatBuffers (PTQ1)"));
  } else {
    const RequestCheck check = check_request(data, size, config_.limits.get());
    if (!check.ok)
      send(error_reply(check.id, check.status, check.message));
    else
      (check.slow ? slow_ : fast_)->submit(check.id, Frame(data, data + size));
  }
  buffer_.consume(size);
  read();
}

void WebSocketSession::send(Frame frame) {
  outbox_.push_back(std::move(frame));
  if (outbox_.size() == 1) write_next();
}

void WebSocketSession::write_next() {
  ws_.binary(true);
  ws_.async_write(boost::asio::buffer(outbox_.front()),
                  [self = shared_from_this()](beast::error_code ec, std::size_t) {
                    if (ec) return;
                    self->outbox_.pop_front();
                    if (!self->outbox_.empty()) self->write_next();
                  });
}

}  // namespace posetree::web
