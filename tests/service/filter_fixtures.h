// The filter tests' library and requests: 24 tagged takes (half of them mirrors) with random-walk
// codes, served with or without KNN's lists; random filters; and the brute-force answers they are
// checked against.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "posetree/daemon/query_handler.h"
#include "posetree/format/index_contents.h"

namespace posetree::test::filters {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using Index = std::shared_ptr<const posetree::daemon::ServedIndex>;

constexpr int kTakes = 24;
// Sorted, as the section keeps them.
extern const std::vector<std::string> kTags;

// 24 takes of 300-700 frames whose codes random-walk, each carrying each tag with odds 0.4, the
// last 12 flagged as the first 12's mirrors; four exemplars, each a quarter of the frames, under a
// tree whose nodes 1 and 2 are leaves.
posetree::IndexContents tagged_library(std::uint32_t seed);

// Serves `c` as it is, or with KNN's lists (few candidates, so probing alone would be inexact)
// and their 8-bit copy.
Index serve(posetree::IndexContents c, bool lists, const std::string& name);

struct Filter {
  std::vector<std::string> include, exclude;
  std::vector<pr::FrameRange> ranges;
  pr::Mirroring mirroring = pr::Mirroring::Both;
};

fb::Offset<pr::Filter> build_filter(fb::FlatBufferBuilder& b, const Filter& f);

struct Answer {
  pr::StatusCode status = pr::StatusCode::Ok;
  std::string message;
  std::vector<std::int64_t> frames;  // library frames, best first
  std::vector<float> distances;
  std::vector<bool> mirrored;  // per match, as the reply flags it
  std::uint64_t candidates = 0;
};

// Builds a request with `body`, answers it, and hands the response to `read`.
template <class Body, class Read>
Answer ask(const posetree::daemon::ServedIndex& index, pr::RequestBody type, Body body,
           fb::FlatBufferBuilder& b, posetree::daemon::Workspace& ws, Read read) {
  b.Finish(pr::CreateRequest(b, 1, 1, type, body.Union()), pr::kRequestIdentifier);
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  const auto handled =
      posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(), limits, stats, ws);
  const auto* response = fb::GetRoot<pr::Response>(handled.data);
  Answer a;
  a.status = handled.status;
  if (response->message()) a.message = response->message()->str();
  if (a.status == pr::StatusCode::Ok) read(*response, a);
  return a;
}

// A KNN request by `code` (k, gap, scope: Region asks for nodes 1 and 2, Motions for `motions`;
// `filter` may be null), answered.
Answer knn(const posetree::daemon::ServedIndex& index, const std::vector<float>& code,
           std::uint32_t k, std::int32_t gap, pr::Scope scope,
           const std::vector<pr::FrameRef>& motions, const Filter* filter,
           posetree::daemon::Workspace& ws);

// The allowed frames, worked out frame by frame from the contents (not the daemon's spans).
std::vector<bool> allowed_frames(const posetree::IndexContents& c, const Filter& f);

// Brute force: every candidate's distance in double, sorted, then the greedy with the gap.
std::vector<std::int64_t> brute_force(const posetree::IndexContents& c,
                                      const std::vector<std::int64_t>& candidates,
                                      const std::vector<float>& q, std::uint32_t k,
                                      std::int32_t gap);

// A random filter: up to two tags to include and to exclude, up to five excluded ranges; or,
// one time in four, a single take less some ranges (a selective filter, ~3 % of the frames).
Filter random_filter(const posetree::IndexContents& c, std::mt19937& rng);

}  // namespace posetree::test::filters
