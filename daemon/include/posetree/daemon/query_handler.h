// Requests in, responses out: the daemon's query logic, free of sockets so tests call it directly.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <flatbuffers/flatbuffers.h>

#include "posetree/daemon/limits.h"
#include "posetree/daemon/request_stats.h"
#include "posetree/daemon/served_index.h"
#include "posetree/encoder/codes.h"
#include "posetree/protocol/protocol.h"

namespace posetree::daemon {

// Per-worker buffers, sized once per index so that steady-state requests do not allocate.
struct Workspace {
  flatbuffers::FlatBufferBuilder builder{1 << 20};
  char message[512] = {};
  // Long requests (Recluster) stop early, answering Internal, once the client's deadline has
  // passed or the daemon is stopping; the server sets both before each request.
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  const std::atomic<bool>* stopping = nullptr;
  // CenterView: edge counts from the selected leaf to every node of its tree (by preorder
  // position), and the leaf's path to the root
  std::vector<std::int32_t> edge_counts;
  std::vector<std::int32_t> root_path;
  // Region
  std::vector<std::pair<std::int32_t, std::int32_t>> slices;  // leaf-order slices of the nodes
  std::vector<std::uint8_t> marked;                           // per level-0 exemplar
  std::vector<std::int32_t> marked_list;                      // the marked exemplars
  std::vector<std::int32_t> marked_leaves;                    // the tree's leaves marked
  std::vector<std::int64_t> run_ids;  // cluster runs of the marked exemplars
  std::vector<std::uint64_t>
      run_bits;  // per 64 runs in frame order: the marked ones (all 0 between requests)
  std::vector<FrameSpan> spans;                      // merged segments
  std::pair<int, std::int32_t> single_node{-1, -1};  // {level >= 1, node} when one leaf is marked
  // Filters (frame_filter.h): the frames a request may use, as sorted spans of library frames
  bool filtered = false;                  // false: every frame
  std::vector<FrameSpan> allowed;         // the allowed frames, sorted, disjoint
  std::int64_t allowed_frames = 0;        // frames in them
  std::vector<FrameSpan> excluded;        // the request's excluded ranges, sorted
  std::vector<FrameSpan> clipped;         // a region's spans cut to the allowed frames
  std::vector<std::uint8_t> tag_marks;    // per clip tag: included, excluded (0 between requests)
  std::vector<std::uint8_t> frame_marks;  // per frame: allowed, during a scan (0 between requests)
  // Knn
  struct Scored {
    // Left uninitialized, so that growing `scored` before a scan writes nothing twice.
    Scored() {}  // NOLINT: not = default, which would zero it in resize()
    Scored(float d, std::int32_t f) : distance(d), frame(f) {}
    float distance;  // squared
    std::int32_t frame;
    bool operator<(const Scored& o) const {
      return distance < o.distance || (distance == o.distance && frame < o.frame);
    }
  };
  std::vector<Scored> scored;            // per candidate
  std::vector<Scored> list_scored;       // per list of the index's inverted file (frame: list)
  std::vector<Scored> bucketed;          // the candidates counting-sorted by distance
  std::vector<Scored> pending;           // candidates scored exactly, not yet taken (a heap)
  std::vector<std::uint32_t> histogram;  // where each bucket ends
  std::vector<std::uint8_t> blocked;     // per frame: too close in time to a result taken
  std::vector<protocol::Match> matches;
  std::vector<std::int32_t> match_frames;  // library frames of the matches
  std::vector<float> query_code;
  std::vector<float> query_offset;  // the query less the 8-bit copy's offsets
  // Raw windows
  std::vector<double> window_xyz;
  std::vector<float> window_poses;
  encoder::EncodeWorkspace tape;
  // Tree (the top tree) and Info: this load's replies, whose id alone changes per request
  // (empty until the first)
  std::vector<std::uint8_t> tree_reply, info_reply;
  // Recluster
  std::vector<protocol::FrameRef> motions;
  std::vector<std::int64_t> motion_frames;
  // A request that does not start on an 8-byte boundary, copied to one (words, so aligned)
  std::vector<std::uint64_t> aligned_request;

  // Sizes every buffer for `index` (call after each load or reload).
  void prepare(const ServedIndex& index, const Limits& limits);
  // The load it was sized for: an id, not an address, since a later load may reuse the address.
  std::uint64_t prepared_for = 0;
};

// What a handled request produced: the response bytes live in the workspace's builder.
struct HandledRequest {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  int type = 0;  // RequestBody value, 0 when unreadable
  protocol::StatusCode status = protocol::StatusCode::Ok;
};

// How long a request can take to answer, which decides the thread that answers it.
enum class RequestCost {
  kMicroseconds,  // the front end answers it at once (errors included)
  kMilliseconds,  // KNN (a raw window too): the front end answers it only while the pool is idle
  kUnbounded,     // Recluster, or any message over 64 KiB (a long list): always the pool
};
RequestCost request_cost(const void* data, std::size_t size, const Limits& limits);

// What the server reads from a request before deciding who answers it.
struct RequestTraits {
  RequestCost cost = RequestCost::kMicroseconds;
  std::uint64_t id = 0;          // 0 when the request is unreadable
  std::uint32_t timeout_ms = 0;  // the client's wait; 0: no limit
};
RequestTraits classify_request(const void* data, std::size_t size, const Limits& limits);

// A reply refusing request `id` with `status` (Busy, ...) without looking at it, built in `ws`.
HandledRequest refuse_request(std::uint64_t id, protocol::StatusCode status, const char* message,
                              Workspace& ws);

// Verifies and answers one request; never throws, whatever the bytes.
HandledRequest handle_request(const ServedIndex& index, const void* data, std::size_t size,
                              const Limits& limits, const RequestStats& stats, Workspace& ws);

}  // namespace posetree::daemon
