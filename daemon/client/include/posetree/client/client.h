// The C++ client of posetreed: what a game engine or studio tool links (FlatBuffers and ZeroMQ
// only). One Client is one connection; use one per thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "posetree/client/curve_keys.h"
#include "posetree/protocol/protocol.h"

namespace zmq {
class context_t;
class socket_t;
}  // namespace zmq

namespace posetree::client {

// One reply: the verified response, or why there is none. ok() means a reply with status Ok.
class Reply {
 public:
  static Reply failure(std::string message);
  static Reply from_bytes(std::vector<std::uint8_t> bytes);

  bool ok() const {
    return response_ != nullptr && response_->status() == protocol::StatusCode::Ok;
  }
  // The daemon's status (Internal when no verifiable reply came back).
  protocol::StatusCode status() const;
  // What went wrong, with the status's name: "OutOfRange: center: exemplar 99 is not in 0..19".
  std::string error() const;
  // The response (null when none came back), and its body when it is of type T.
  const protocol::Response* response() const { return response_; }
  // The reply's bytes as they came (a relay forwards them unchanged); empty when none came back.
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  template <class T>
  const T* body() const {
    return response_ ? response_->body_as<T>() : nullptr;
  }

 private:
  std::vector<std::uint8_t> bytes_;
  const protocol::Response* response_ = nullptr;
  std::string transport_error_;
};

// Which frames a request may use: clips with every include tag and none of the exclude tags
// (Info's tags), less the excluded ranges. Empty: every frame.
struct FrameFilter {
  std::vector<std::string> include_tags, exclude_tags;
  std::vector<protocol::FrameRange> excluded_ranges;
  protocol::Mirroring mirroring = protocol::Mirroring::Both;  // of an index built with --mirror
  bool empty() const {
    return include_tags.empty() && exclude_tags.empty() && excluded_ranges.empty() &&
           mirroring == protocol::Mirroring::Both;
  }
};

// A source skeleton whose own joints a raw window carries instead of the 16 (the daemon maps them
// with the importer's joint maps: built-in, else detected by name): names, parents (-1: the root;
// parents before children) and the rest pose (joints x 3; empty: the window's first frame).
struct SourceSkeleton {
  std::vector<std::string> joint_names;
  std::vector<std::int32_t> joint_parents;
  std::vector<float> rest;
  bool empty() const { return joint_names.empty(); }
};

struct KnnOptions {
  std::uint32_t k = 10;
  int min_gap = -1;    // frames between two results of one clip; -1: the daemon's window
  bool exact = false;  // scan every code even where the index has KNN's lists
  protocol::Scope scope = protocol::Scope::Library;
  std::vector<std::int32_t> region_nodes;        // scope Region
  std::optional<protocol::TreeRef> region_tree;  // the tree they belong to; none: the top tree
  std::vector<protocol::FrameRef> motions;       // scope Motions
  FrameFilter filter;  // rank only these frames of the scope (then always exactly)
};

struct ReclusterOptions {
  double preference_factor = 1.0;    // preference = factor x median similarity ...
  std::optional<double> preference;  // ... or this absolute value
  double damping = 0.5;
  std::uint32_t max_iter = 200;
  std::uint32_t convergence_iter = 15;
  std::uint32_t min_length = 1;                  // region segments shorter than this are left out
  std::optional<protocol::TreeRef> region_tree;  // recluster_region's tree; none: the top tree
  FrameFilter filter;                            // cluster only the allowed motions or frames
};

class Client {
 public:
  // Connects (lazily, as ZeroMQ does) to `endpoint`; a call waits at most `timeout_ms`, in all
  // (for a connection, then for the reply), and tells the daemon so: work still queued when the
  // client has stopped waiting is dropped there. After a timeout the connection is replaced.
  // With `curve`, the connection is encrypted and authenticated (ZeroMQ CURVE): the daemon must
  // have that server key and list this client's public key; a refused key gets no reply.
  explicit Client(const std::string& endpoint = protocol::kDefaultEndpoint, int timeout_ms = 5000,
                  std::optional<CurveClientKeys> curve = std::nullopt);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  Reply info();
  // `tree`: which tree of the hierarchy (protocol's TreeRef); none: the top tree.
  Reply tree(const std::optional<protocol::TreeRef>& tree = std::nullopt);
  Reply center(std::int32_t exemplar, const std::optional<protocol::TreeRef>& tree = std::nullopt);
  Reply region(const std::vector<std::int32_t>& nodes, std::uint32_t min_length = 1,
               std::uint32_t limit = 10000,
               const std::optional<protocol::TreeRef>& tree = std::nullopt,
               const FrameFilter& filter = {});
  Reply knn_frame(protocol::FrameRef frame, const KnnOptions& options);
  Reply knn_code(const std::vector<float>& code, const KnnOptions& options);
  // positions: frames x 16 x 3 joint positions (Y up), as the daemon's Knn WindowQuery; with a
  // `skeleton`, frames x its joints x 3 global positions (any up axis).
  Reply knn_window(const std::vector<float>& positions, float fps, const KnnOptions& options,
                   const SourceSkeleton& skeleton = {});
  Reply recluster_motions(const std::vector<protocol::FrameRef>& motions,
                          const ReclusterOptions& options);
  Reply recluster_region(const std::vector<std::int32_t>& nodes, const ReclusterOptions& options);
  Reply poses(const std::vector<protocol::FrameRef>& frames);
  Reply clip(std::uint32_t clip, std::uint32_t start = 0, std::uint32_t count = 0xFFFFFFFFu);
  Reply stats();

  // Sends any bytes as a request and waits for the reply with `expect_id` (tests, fuzzing).
  Reply send_raw(const void* data, std::size_t size, std::uint64_t expect_id);

  // Lazy Pirate retries: a call splits its timeout into `attempts` equal waits; when one ends
  // without a reply (a replica behind posetree-broker died with the request, a connection
  // dropped), the request goes again on a fresh connection. Every posetree request only reads,
  // so a repeat is harmless. 1 (the default): one wait of the whole timeout.
  void set_attempts(int attempts);
  // Requests sent again so far.
  std::uint64_t retries() const { return retries_; }
  // Without waiting (a live stream keeps requests outstanding while frames arrive): sends a
  // KNN of `floats` raw window values and returns its id, or 0 when it could not be sent (the
  // connection is then replaced); take_reply waits at most `wait_ms` for that id's reply
  // (nullopt: none yet), or with kAnyReply for the next reply whatever its id (the caller
  // matches it; with several outstanding, the daemon's workers may answer them out of order);
  // abandon replaces the connection, so a late reply never arrives.
  static constexpr std::uint64_t kAnyReply = ~std::uint64_t{0};  // ids count up from 1
  std::uint64_t send_knn_window(const float* positions, std::size_t floats, float fps,
                                const KnnOptions& options, const SourceSkeleton& skeleton = {});
  std::optional<Reply> take_reply(std::uint64_t id, int wait_ms);
  void abandon() { reconnect(); }

 private:
  // Finishes `body` of `type` (built in builder_) into a request with the next id and sends it.
  Reply call(protocol::RequestBody type, flatbuffers::Offset<void> body);
  // One send of the request and the wait for its reply, at most `wait_ms`.
  Reply attempt(const void* data, std::size_t size, std::uint64_t expect_id, int wait_ms);
  // Finishes it only, returning its id.
  std::uint64_t finish(protocol::RequestBody type, flatbuffers::Offset<void> body);
  Reply exchange(std::uint64_t id, std::chrono::steady_clock::time_point deadline, int wait_ms);
  // The reply with `id` (or id 0; any id for kAnyReply) by `deadline`; nullopt when none came.
  std::optional<Reply> receive(std::uint64_t id, std::chrono::steady_clock::time_point deadline);
  // Sends the finished request in builder_; false (the connection replaced) when it could not.
  bool send_built();
  // A fresh socket to endpoint_ (Lazy Pirate): nothing queued on the old one is ever sent.
  void reconnect();

  std::unique_ptr<zmq::context_t> context_;
  std::unique_ptr<zmq::socket_t> socket_;
  std::unique_ptr<flatbuffers::FlatBufferBuilder> builder_;
  std::string endpoint_;
  std::optional<CurveClientKeys> curve_;
  std::uint64_t next_id_ = 1;
  int timeout_ms_;
  int attempts_ = 1;
  std::uint64_t retries_ = 0;
};

// A status code's name ("OutOfRange").
const char* status_name(protocol::StatusCode status);

}  // namespace posetree::client
