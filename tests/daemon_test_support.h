// What the daemon's end-to-end tests share: the tiny index opened directly (to compare the
// daemon's answers with), a log file per daemon, and a request sent from a bare ZeroMQ socket.
#pragma once

#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <zmq.hpp>

#include "posetree/client/client.h"
#include "posetree/format/index_contents.h"
#include "test_support.h"

namespace posetree::test {

using client::Reply;

struct Direct {
  MappedIndex mapped;
  IndexView view;
};

inline Direct open_direct(const std::string& path) {
  auto mapped = MappedIndex::open(path, true);
  REQUIRE(mapped.ok());
  auto view = IndexView::from(mapped.value());
  REQUIRE(view.ok());
  return Direct{std::move(mapped.value()), std::move(view.value())};
}

inline std::string log_path(const std::string& name) {
  return posetree::test::make_temp_dir("daemon-log") + "/" + name + ".log";
}

// Sends one finished request from a raw socket of `type` (no posetree client), with no empty
// delimiter frame of our own; the reply must come back as a single frame.
inline Reply raw_socket_call(const std::string& endpoint, zmq::socket_type type,
                             const flatbuffers::FlatBufferBuilder& request) {
  zmq::context_t context;
  zmq::socket_t socket(context, type);
  socket.set(zmq::sockopt::linger, 0);
  socket.set(zmq::sockopt::rcvtimeo, 5000);
  socket.connect(endpoint);
  socket.send(zmq::const_buffer(request.GetBufferPointer(), request.GetSize()));
  zmq::message_t reply;
  if (!socket.recv(reply)) return Reply::failure("no reply");
  if (reply.more()) return Reply::failure("a reply of several frames");
  const auto* bytes = static_cast<const std::uint8_t*>(reply.data());
  return Reply::from_bytes(std::vector<std::uint8_t>(bytes, bytes + reply.size()));
}

}  // namespace posetree::test
