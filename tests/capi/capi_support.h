// What the C API tests share: the tiny index opened both through posetree.h and directly, with the
// daemon's handle_request as the reference every C answer must equal.
#pragma once

#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "posetree.h"
#include "posetree/daemon/query_handler.h"

namespace posetree::capi_test {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;

// The C handle, closed with its owner.
struct Handle {
  posetree_index* index = nullptr;
  explicit Handle(const char* path, std::uint32_t slots = 0);
  ~Handle() { posetree_close(index); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
};

// The daemon's handler on the same file, without the C API.
struct Reference {
  std::shared_ptr<const daemon::ServedIndex> index;
  daemon::Limits limits;
  daemon::RequestStats stats;
  daemon::Workspace ws;
  std::vector<std::uint8_t> reply;
  explicit Reference(const char* path);
  // The handler's response to the request body that `make` builds (Ok is required).
  template <class Make>
  const pr::Response& ask(pr::RequestBody type, Make&& make) {
    fb::FlatBufferBuilder b;
    const fb::Offset<void> body = make(b);
    b.Finish(pr::CreateRequest(b, 1, 1, type, body), pr::kRequestIdentifier);
    const auto handled =
        daemon::handle_request(*index, b.GetBufferPointer(), b.GetSize(), limits, stats, ws);
    reply.assign(handled.data, handled.data + handled.size);
    const auto* response = fb::GetRoot<pr::Response>(reply.data());
    INFO((response->message() ? response->message()->str() : std::string()));
    REQUIRE(response->status() == pr::StatusCode::Ok);
    return *response;
  }
};

// A KNN result whose matches go into `matches` (its size is the capacity).
inline posetree_knn_result knn_result_into(std::vector<posetree_match>& matches) {
  posetree_knn_result r;
  posetree_knn_result_init(&r);
  r.matches = matches.data();
  r.match_capacity = matches.size();
  return r;
}

inline constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

}  // namespace posetree::capi_test
