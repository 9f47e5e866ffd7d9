// posetree-web's checks before forwarding: the verifier, the daemon's limits, the lanes, its own
// error replies, and the static files' path rules.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "error_reply.h"
#include "gateway_limits.h"
#include "request_check.h"
#include "static_files.h"

namespace pr = posetree::protocol;
namespace fb = flatbuffers;
using posetree::web::check_request;
using posetree::web::GatewayLimits;

namespace {

std::vector<std::uint8_t> finish(fb::FlatBufferBuilder& b, std::uint64_t id, pr::RequestBody type,
                                 fb::Offset<void> body) {
  b.Finish(pr::CreateRequest(b, id, 1, type, body), pr::kRequestIdentifier);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

std::vector<std::uint8_t> knn_request(std::uint64_t id, std::uint32_t k, bool window) {
  fb::FlatBufferBuilder b;
  fb::Offset<void> query;
  if (window) {
    query = pr::CreateWindowQuery(b, b.CreateVector(std::vector<float>(61 * 48, 0.f))).Union();
  } else {
    const pr::FrameRef f(0, 10);
    query = pr::CreateFrameQuery(b, &f).Union();
  }
  const auto knn = pr::CreateKnnRequest(
      b, window ? pr::KnnQuery::WindowQuery : pr::KnnQuery::FrameQuery, query, k);
  return finish(b, id, pr::RequestBody::KnnRequest, knn.Union());
}

std::vector<std::uint8_t> region_request(std::uint64_t id, std::size_t nodes) {
  fb::FlatBufferBuilder b;
  const auto r = pr::CreateRegionRequest(b, b.CreateVector(std::vector<std::int32_t>(nodes, 0)));
  return finish(b, id, pr::RequestBody::RegionRequest, r.Union());
}

}  // namespace

TEST_CASE("a well-formed request passes with its id, on the fast lane", "[web]") {
  const auto bytes = knn_request(42, 10, false);
  const auto check = check_request(bytes.data(), bytes.size(), GatewayLimits{});
  CHECK(check.ok);
  CHECK(check.id == 42);
  CHECK_FALSE(check.slow);
}

TEST_CASE("raw windows and Recluster go to the slow lane", "[web]") {
  const auto window = knn_request(7, 10, true);
  CHECK(check_request(window.data(), window.size(), GatewayLimits{}).slow);
  fb::FlatBufferBuilder b;
  const auto r =
      finish(b, 8, pr::RequestBody::ReclusterRequest,
             pr::CreateReclusterRequest(b, 0, b.CreateVector(std::vector<int>{3})).Union());
  const auto check = check_request(r.data(), r.size(), GatewayLimits{});
  CHECK(check.ok);
  CHECK(check.slow);
}

TEST_CASE("k above the daemon's max_k is refused with the request's id", "[web]") {
  GatewayLimits limits;
  limits.max_k = 50;
  const auto ok = knn_request(3, 50, false);
  CHECK(check_request(ok.data(), ok.size(), limits).ok);
  const auto over = knn_request(3, 51, false);
  const auto check = check_request(over.data(), over.size(), limits);
  CHECK_FALSE(check.ok);
  CHECK(check.id == 3);
  CHECK(check.status == pr::StatusCode::Oversized);
  CHECK(check.message == "gateway: knn: k 51 is above the daemon's max_k 50");
}

TEST_CASE("lists beyond max_list and frames beyond max_message_bytes are refused", "[web]") {
  GatewayLimits limits;
  limits.max_list = 100;
  const auto fits = region_request(5, 100);
  CHECK(check_request(fits.data(), fits.size(), limits).ok);
  const auto longer = region_request(5, 101);
  const auto check = check_request(longer.data(), longer.size(), limits);
  CHECK(check.status == pr::StatusCode::Oversized);
  CHECK(check.message == "gateway: region.nodes has 101 entries, the daemon's limit is 100");
  limits.max_message_bytes = fits.size() - 1;
  const auto big = check_request(fits.data(), fits.size(), limits);
  CHECK(big.status == pr::StatusCode::Oversized);
  CHECK(big.id == 0);
}

TEST_CASE("bytes that are not a verifiable request are Malformed, and id 0 is refused", "[web]") {
  const std::vector<std::uint8_t> junk{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  CHECK(check_request(junk.data(), junk.size(), GatewayLimits{}).status ==
        pr::StatusCode::Malformed);
  auto truncated = knn_request(9, 10, false);
  truncated.resize(truncated.size() / 2);
  CHECK(check_request(truncated.data(), truncated.size(), GatewayLimits{}).status ==
        pr::StatusCode::Malformed);
  const auto zero = knn_request(0, 10, false);
  CHECK(check_request(zero.data(), zero.size(), GatewayLimits{}).status ==
        pr::StatusCode::InvalidArgument);
}

TEST_CASE("the gateway's error replies are verifiable responses", "[web]") {
  const auto bytes = posetree::web::error_reply(77, pr::StatusCode::Internal, "gateway: down");
  fb::Verifier verifier(bytes.data(), bytes.size());
  REQUIRE(verifier.VerifyBuffer<pr::Response>(pr::kResponseIdentifier));
  const auto* r = fb::GetRoot<pr::Response>(bytes.data());
  CHECK(r->id() == 77);
  CHECK(r->status() == pr::StatusCode::Internal);
  CHECK(r->message()->str() == "gateway: down");
}

TEST_CASE("limits come from Info's limits_json, defaults where it is silent", "[web]") {
  const auto limits = posetree::web::parse_limits_json(R"({"max_k": 7, "max_message_bytes": 99})");
  CHECK(limits.max_k == 7);
  CHECK(limits.max_message_bytes == 99);
  CHECK(limits.max_list == GatewayLimits{}.max_list);
  CHECK(limits.from_daemon);
  CHECK_THROWS(posetree::web::parse_limits_json("{"));
}

TEST_CASE("static files stay inside their folder", "[web]") {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / "posetree-web-static-test";
  fs::create_directories(root / "sub");
  std::ofstream(root / "index.html") << "x";
  std::ofstream(root / "viewer.js") << "x";
  std::ofstream(root / ".hidden") << "x";
  using posetree::web::resolve_static;
  CHECK(resolve_static(root, "/") == root / "index.html");
  CHECK(resolve_static(root, "/viewer.js?v=1") == root / "viewer.js");
  CHECK_FALSE(resolve_static(root, "/../etc/passwd"));
  CHECK_FALSE(resolve_static(root, "/%2e%2e/etc/passwd"));
  CHECK_FALSE(resolve_static(root, "/.hidden"));
  CHECK_FALSE(resolve_static(root, "/sub"));
  CHECK_FALSE(resolve_static(root, "/missing.js"));
  CHECK_FALSE(resolve_static(root, "viewer.js"));
  CHECK(std::string(posetree::web::mime_type(root / "viewer.js")).rfind("text/javascript", 0) == 0);
  fs::remove_all(root);
}
