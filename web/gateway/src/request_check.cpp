#include "request_check.h"

#include <string>
#include <vector>

#include "posetree/protocol/verified_request.h"

namespace posetree::web {

namespace pr = posetree::protocol;

namespace {

RequestCheck refuse(std::uint64_t id, pr::StatusCode status, std::string message) {
  RequestCheck check;
  check.id = id;
  check.status = status;
  check.message = "gateway: " + std::move(message);
  return check;
}

template <class Vector>
std::size_t length(const Vector* v) {
  return v ? v->size() : 0;
}

// The daemon's bounds on one body; an empty string when it is within them.
std::string over_limits(const pr::Request& request, const GatewayLimits& limits) {
  const auto too_long = [&](const char* field, std::size_t n, std::size_t bound) {
    return n > bound ? std::string(field) + " has " + std::to_string(n) +
                           " entries, the daemon's limit is " + std::to_string(bound)
                     : std::string();
  };
  switch (request.body_type()) {
    case pr::RequestBody::KnnRequest: {
      const auto* knn = request.body_as_KnnRequest();
      if (knn == nullptr) return {};
      if (knn->k() > limits.max_k)
        return "knn: k " + std::to_string(knn->k()) + " is above the daemon's max_k " +
               std::to_string(limits.max_k);
      std::string e = too_long("knn.region_nodes", length(knn->region_nodes()), limits.max_list);
      if (e.empty()) e = too_long("knn.motions", length(knn->motions()), limits.max_list);
      return e;
    }
    case pr::RequestBody::RegionRequest: {
      const auto* region = request.body_as_RegionRequest();
      return region ? too_long("region.nodes", length(region->nodes()), limits.max_list) : "";
    }
    case pr::RequestBody::ReclusterRequest: {
      const auto* r = request.body_as_ReclusterRequest();
      if (r == nullptr) return {};
      std::string e = too_long("recluster.motions", length(r->motions()), limits.max_recluster);
      if (e.empty())
        e = too_long("recluster.region_nodes", length(r->region_nodes()), limits.max_list);
      return e;
    }
    case pr::RequestBody::PosesRequest: {
      const auto* poses = request.body_as_PosesRequest();
      return poses ? too_long("poses.frames", length(poses->frames()), limits.max_list) : "";
    }
    default:
      return {};
  }
}

bool is_slow(const pr::Request& request) {
  if (request.body_type() == pr::RequestBody::ReclusterRequest) return true;
  const auto* knn = request.body_as_KnnRequest();
  return knn != nullptr && knn->query_type() == pr::KnnQuery::WindowQuery;
}

}  // namespace

RequestCheck check_request(const std::uint8_t* bytes, std::size_t size,
                           const GatewayLimits& limits) {
  if (size > limits.max_message_bytes)
    return refuse(0, pr::StatusCode::Oversized,
                  "a request of " + std::to_string(size) +
                      " bytes is above the daemon's max_message_bytes " +
                      std::to_string(limits.max_message_bytes));
  thread_local std::vector<std::uint64_t> copy;
  // The daemon's own reading: its Verifier bounds, identifier and alignment.
  const pr::Request* verified = pr::verified_request(bytes, size, copy);
  if (verified == nullptr)
    return refuse(0, pr::StatusCode::Malformed,
                  "a frame of " + std::to_string(size) +
                      " bytes is not a verifiable posetree request (identifier PTQ1)");
  const pr::Request& request = *verified;
  if (request.id() == 0)
    return refuse(0, pr::StatusCode::InvalidArgument,
                  "request id 0 is reserved for replies to unreadable frames");
  const std::string over = over_limits(request, limits);
  if (!over.empty()) return refuse(request.id(), pr::StatusCode::Oversized, over);
  RequestCheck check;
  check.ok = true;
  check.id = request.id();
  check.slow = is_slow(request);
  return check;
}

}  // namespace posetree::web
