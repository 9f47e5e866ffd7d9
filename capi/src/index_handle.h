// What a posetree_index handle holds, and how a C API call runs one request through the daemon's
// handler; private to the C API library.
#pragma once

#include <algorithm>
#include <cstdarg>
#include <cstring>
#include <exception>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include "posetree.h"
#include "posetree/daemon/query_handler.h"

namespace posetree::capi {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;

// One query's buffers: the request being built and the handler's workspace (the reply lives in
// it); a call holds the slot's mutex from building the request to copying the reply out.
struct Slot {
  std::mutex mutex;
  fb::FlatBufferBuilder request{64 * 1024};
  daemon::Workspace workspace;
};

}  // namespace posetree::capi

struct posetree_index {
  std::shared_ptr<const posetree::daemon::ServedIndex> served;
  posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;  // the handler wants one; nothing reads it
  std::unique_ptr<posetree::capi::Slot[]> slots;
  std::size_t slot_count = 0;
  // Info and Tree, answered once at open by the handler, with the C views of them.
  std::string build_id, metadata_json, limits_json;
  std::vector<std::string> clip_names, clip_sources;
  std::vector<std::uint64_t> clip_first_frames;
  std::vector<std::uint32_t> clip_frame_counts;
  std::vector<std::string> tags;                    // Info's tags
  std::vector<std::vector<std::string>> clip_tags;  // each clip's
  std::vector<const char*> tag_views;               // C views of them
  std::vector<std::vector<const char*>> clip_tag_views;
  std::vector<std::uint32_t> clip_mirrored;
  std::vector<std::int32_t> clip_mirror;
  std::vector<std::int32_t> tree_edges, tree_parent;
  std::vector<posetree_frame_ref> tree_leaves;
  std::vector<float> tree_layout;
  posetree_info info{};
  posetree_tree tree{};
};

namespace posetree::capi {

// Sets the calling thread's message and returns `status`.
posetree_status fail(posetree_status status, const char* format, ...)
    __attribute__((format(printf, 2, 3)));

// A caller's struct read into `out` (already holding the defaults): only the first struct_size
// bytes are the caller's, so that structs built against an older header stay readable.
template <class T>
bool read_struct(const T* in, T& out, const char* what, posetree_status& status) {
  if (in == nullptr) {
    status = fail(POSETREE_INVALID_ARGUMENT, "%s is NULL", what);
    return false;
  }
  if (in->struct_size < sizeof(std::size_t) || in->struct_size > sizeof(T)) {
    status = fail(POSETREE_INVALID_HANDLE,
                  "%s: struct_size %zu is not one this library reads (at most %zu; call its "
                  "_init function)",
                  what, in->struct_size, sizeof(T));
    return false;
  }
  std::memcpy(static_cast<void*>(&out), in, in->struct_size);
  return true;
}

// The caller's request and result structs over their defaults; false (with `status`) when
// either is unreadable.
template <class Q, class R>
inline bool read_call(const posetree_index* index, const Q* request, Q& q, R* result, R& r,
                      const char* call, posetree_status& status) {
  if (index == nullptr) {
    status = fail(POSETREE_INVALID_HANDLE, "%s: NULL handle", call);
    return false;
  }
  return read_struct(request, q, call, status) && read_struct(result, r, call, status);
}

// The result back into the caller's struct, its first struct_size bytes only.
template <class T>
void write_struct(T* dst, const T& src) {
  std::memcpy(static_cast<void*>(dst), &src, src.struct_size);
}

// Copies what fits of n elements into dst (capacity long; NULL is capacity 0) and records n;
// false when they did not all fit.
template <class T>
bool fill(T* dst, std::size_t capacity, const void* src, std::size_t n, std::size_t& count) {
  count = n;
  if (dst != nullptr && src != nullptr)
    std::memcpy(static_cast<void*>(dst), src, std::min(n, capacity) * sizeof(T));
  return n <= capacity;
}

// BUFFER_TOO_SMALL naming the call and the array that was short.
posetree_status too_small(const char* call, const char* field, std::size_t needed,
                          std::size_t capacity);

// INVALID_ARGUMENT when a caller's array is NULL but said to hold n > 0 elements.
bool check_array(const void* data, std::size_t n, const char* call, const char* field,
                 posetree_status& status);

// f(), with an exception (an allocation that failed) as INTERNAL: none crosses the C API.
template <class F>
posetree_status guarded(const char* call, F&& f) {
  try {
    return f();
  } catch (const std::bad_alloc&) {
    return fail(POSETREE_INTERNAL, "%s: out of memory", call);
  } catch (const std::exception& e) {
    return fail(POSETREE_INTERNAL, "%s: %s", call, e.what());
  } catch (...) {
    return fail(POSETREE_INTERNAL, "%s: an unknown exception", call);
  }
}

// What a request adds to the builder: its body's type and offset.
struct Body {
  pr::RequestBody type = pr::RequestBody::NONE;
  fb::Offset<void> offset;
};

// Takes a free slot (or waits for one), builds the request with `build(builder)`, runs the
// daemon's handle_request on it, and hands an Ok response to `read(response)`; a failed reply's
// status and message come back as the call's.
template <class Build, class Read>
posetree_status run_request(posetree_index& index, Build&& build, Read&& read,
                            std::uint32_t timeout_ms = 0);

// The slot the calling thread should use: a free one if any, else its usual one once free.
Slot& acquire_slot(posetree_index& index, std::unique_lock<std::mutex>& lock);
// The outcome of one handled request: Ok with its response, or the failure as the call's status.
posetree_status checked_response(const daemon::HandledRequest& handled,
                                 const pr::Response*& response);

template <class Build, class Read>
posetree_status run_request(posetree_index& index, Build&& build, Read&& read,
                            std::uint32_t timeout_ms) {
  std::unique_lock<std::mutex> lock;
  Slot& slot = acquire_slot(index, lock);
  fb::FlatBufferBuilder& b = slot.request;
  b.Clear();
  const Body body = build(b);
  b.Finish(pr::CreateRequest(b, 0, pr::kProtocolVersion, body.type, body.offset, timeout_ms),
           pr::kRequestIdentifier);
  daemon::Workspace& ws = slot.workspace;
  ws.deadline = timeout_ms == 0
                    ? std::chrono::steady_clock::time_point::max()
                    : std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  const daemon::HandledRequest handled = daemon::handle_request(
      *index.served, b.GetBufferPointer(), b.GetSize(), index.limits, index.stats, ws);
  const pr::Response* response = nullptr;
  const posetree_status status = checked_response(handled, response);
  if (status != POSETREE_OK) return status;
  return read(*response);
}

// The caller's filter as the protocol's (none when NULL or empty); false, with `status`, when
// its struct or arrays are unreadable.
bool read_filter(const posetree_filter* filter, posetree_filter& out, const char* call,
                 posetree_status& status);
fb::Offset<pr::Filter> filter_offset(fb::FlatBufferBuilder& b, const posetree_filter& f);

// A vector of the caller's array for a request; none (absent, as the C++ client sends) when empty.
template <class T>
fb::Offset<fb::Vector<T>> array_vector(fb::FlatBufferBuilder& b, const T* data, std::size_t n) {
  if (n == 0 || data == nullptr) return 0;
  return b.CreateVector(data, n);
}
// The same for structs laid out as the protocol's (posetree_frame_ref as FrameRef).
template <class Protocol, class C>
fb::Offset<fb::Vector<const Protocol*>> struct_vector(fb::FlatBufferBuilder& b, const C* data,
                                                      std::size_t n) {
  static_assert(sizeof(C) == sizeof(Protocol), "the C struct mirrors the protocol's");
  if (n == 0 || data == nullptr) return 0;
  return b.CreateVectorOfStructs(reinterpret_cast<const Protocol*>(data), n);
}

}  // namespace posetree::capi
