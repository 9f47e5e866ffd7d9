// Helpers of the daemon's network tests: key pairs, endpoints, raw requests and Stats.
#pragma once

#include <cstdint>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "daemon_process.h"
#include "posetree/client/client.h"
#include "posetree/client/curve_keys.h"

namespace posetree::test::network {

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A fresh key pair written as PREFIX.key and PREFIX.pub.
inline client::CurveKeyFile make_keys(const std::string& prefix) {
  client::CurveKeyFile keys = client::generate_curve_key_pair();
  REQUIRE(keys.ok());
  REQUIRE(client::write_curve_key_files(keys, prefix).empty());
  return keys;
}

inline client::CurveClientKeys client_keys(const client::CurveKeyFile& server,
                                           const client::CurveKeyFile& own) {
  return {server.public_key, own.public_key, own.secret_key};
}

// A daemon bound to every interface, reached at `host` on the port it picked.
inline std::string endpoint_at(const DaemonProcess& daemon, const std::string& host) {
  return "tcp://" + host + daemon.endpoint().substr(daemon.endpoint().rfind(':'));
}

// A daemon bound to every interface, reached over loopback on the port it picked.
inline std::string loopback_endpoint(const DaemonProcess& daemon) {
  return endpoint_at(daemon, "127.0.0.1");
}

inline const protocol::StatsResponse* stats_of(const client::Reply& reply) {
  REQUIRE(reply.ok());
  return reply.body<protocol::StatsResponse>();
}

// A finished request as bytes, for raw sockets.
inline std::vector<std::uint8_t> request_bytes(
    std::uint64_t id, protocol::RequestBody type,
    const std::function<flatbuffers::Offset<void>(flatbuffers::FlatBufferBuilder&)>& body,
    std::uint32_t timeout_ms = 0) {
  flatbuffers::FlatBufferBuilder b;
  const auto payload = body(b);
  protocol::RequestBuilder r(b);
  r.add_id(id);
  r.add_version(1);
  r.add_body_type(type);
  r.add_body(payload);
  r.add_timeout_ms(timeout_ms);
  b.Finish(r.Finish(), protocol::kRequestIdentifier);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

inline std::vector<std::uint8_t> info_request(std::uint64_t id) {
  return request_bytes(
      id, protocol::RequestBody::InfoRequest,
      [](flatbuffers::FlatBufferBuilder& b) { return protocol::CreateInfoRequest(b).Union(); });
}

}  // namespace posetree::test::network
