// libFuzzer target: the daemon's request handler must answer any bytes without crashing. Odd first
// bytes are sent as they are (the verifier's side); even ones build a well-formed request of a
// type and field values drawn from the bytes (the handlers' bounds and argument checks), and a
// flags byte leaves out what the schema makes optional: the body, a KNN query, a query's fields.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "posetree/daemon/query_handler.h"

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;

// Reads values from the fuzzer's bytes, zero once they run out.
struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t at = 0;
  template <class T>
  T next() {
    T v{};
    if (at + sizeof(T) <= size) std::memcpy(&v, data + at, sizeof(T));
    at += sizeof(T);
    return v;
  }
  std::uint32_t small(std::uint32_t bound) { return next<std::uint16_t>() % bound; }
};

// The golden v1 index (one level), or v3's (a level above its exemplars).
const posetree::daemon::ServedIndex& served(bool levels) {
  static const auto load = [](const char* path) {
    auto loaded = posetree::daemon::ServedIndex::load(path);
    if (!loaded) std::abort();
    return loaded.value();
  };
  static const std::shared_ptr<const posetree::daemon::ServedIndex> one =
      load(POSETREE_SOURCE_DIR "/tests/fixtures/golden-v1.ptree");
  static const std::shared_ptr<const posetree::daemon::ServedIndex> three =
      load(POSETREE_SOURCE_DIR "/tests/fixtures/golden-v3.ptree");
  return levels ? *three : *one;
}

// What a request leaves out (the flags byte after the type).
constexpr std::uint8_t kOmitBody = 1;         // body_type set, body absent
constexpr std::uint8_t kOmitQuery = 2;        // a KNN query_type set, query absent
constexpr std::uint8_t kOmitQueryFields = 4;  // a KNN query without its motion, code or positions

fb::Offset<void> body(fb::FlatBufferBuilder& b, Bytes& in, pr::RequestBody type,
                      std::uint8_t omit) {
  const auto ints = [&](std::uint32_t n) {
    std::vector<std::int32_t> v;
    for (std::uint32_t i = 0; i < n; ++i) v.push_back(in.next<std::int32_t>() % 64);
    return b.CreateVector(v);
  };
  const auto frames = [&](std::uint32_t n) {
    std::vector<pr::FrameRef> v;
    for (std::uint32_t i = 0; i < n; ++i)
      v.emplace_back(in.next<std::uint8_t>() % 3, in.next<std::uint16_t>() % 64);
    return b.CreateVectorOfStructs(v);
  };
  const auto floats = [&](std::uint32_t n) {
    std::vector<float> v;
    for (std::uint32_t i = 0; i < n; ++i) v.push_back(in.next<float>());
    return b.CreateVector(v);
  };
  // A tree of the hierarchy, often out of range, or none (the top tree).
  pr::TreeRef tree_ref;
  const auto tree = [&]() -> const pr::TreeRef* {
    if ((in.next<std::uint8_t>() & 1) == 0) return nullptr;
    tree_ref = pr::TreeRef(in.small(3), in.small(6));
    return &tree_ref;
  };
  switch (type) {
    case pr::RequestBody::CenterViewRequest:
      return pr::CreateCenterViewRequest(b, in.next<std::int32_t>() % 64, tree()).Union();
    case pr::RequestBody::RegionRequest:
      return pr::CreateRegionRequest(b, ints(in.small(8)), in.next<std::uint8_t>(),
                                     in.next<std::uint16_t>(), tree())
          .Union();
    case pr::RequestBody::KnnRequest: {
      const auto kind = static_cast<pr::KnnQuery>(in.next<std::uint8_t>() % 4);
      fb::Offset<void> query;
      const bool empty_query = (omit & kOmitQueryFields) != 0;
      if (kind == pr::KnnQuery::FrameQuery) {
        const pr::FrameRef f(in.next<std::uint8_t>() % 3, in.next<std::uint16_t>() % 64);
        query = pr::CreateFrameQuery(b, empty_query ? nullptr : &f).Union();
      } else if (kind == pr::KnnQuery::CodeQuery) {
        const auto code = floats(in.next<std::uint8_t>() % 2 ? 128 : in.small(200));
        query = pr::CreateCodeQuery(b, empty_query ? 0 : code).Union();
      } else if (kind == pr::KnnQuery::WindowQuery) {
        // Half the windows are a source skeleton's joints: names the maps know or not, parents
        // often out of order (a cycle must be refused, not walked), a rest pose or none.
        static const std::vector<std::string> kWords = {
            "Hips",         "Spine",       "Neck",      "Head",
            "LeftArm",      "LeftForeArm", "LeftHand",  "RightArm",
            "RightForeArm", "RightHand",   "LeftUpLeg", "LeftLeg",
            "LeftFoot",     "RightUpLeg",  "RightLeg",  "RightFoot",
            "lfemur",       "thorax",      "x",         ""};
        const std::uint32_t joints = in.next<std::uint8_t>() % 2 ? 0 : in.small(24);
        const std::uint32_t per_frame = joints ? 3 * joints : 48;
        const auto positions = floats(per_frame * in.small(70) + in.small(2));
        std::vector<std::string> names;
        std::vector<std::int32_t> parents;
        for (std::uint32_t j = 0; j < joints; ++j) {
          names.push_back(kWords[in.small(static_cast<std::uint32_t>(kWords.size()))]);
          parents.push_back(in.next<std::uint8_t>() % 4 ? static_cast<std::int32_t>(j) - 1
                                                        : in.next<std::int8_t>());
        }
        if (joints && in.next<std::uint8_t>() % 4 == 0) parents.pop_back();
        const auto name_vector = joints ? b.CreateVectorOfStrings(names) : 0;
        const auto parent_vector = joints ? b.CreateVector(parents) : 0;
        const auto rest = joints && in.next<std::uint8_t>() % 2 ? floats(3 * joints) : 0;
        const float fps = in.next<std::uint8_t>() % 2 ? 30.0f : in.next<float>();
        query = pr::CreateWindowQuery(b, empty_query ? 0 : positions, fps, name_vector,
                                      parent_vector, rest)
                    .Union();
      }
      if (omit & kOmitQuery) query = 0;  // query_type set, query absent
      const std::uint32_t k = in.small(40);
      const auto scope = static_cast<pr::Scope>(in.next<std::uint8_t>() % 4);
      const auto nodes = ints(in.small(4));
      const auto motions = frames(in.small(6));
      return pr::CreateKnnRequest(b, kind, query, k, scope, nodes, motions, in.next<std::int8_t>(),
                                  false, tree())
          .Union();
    }
    case pr::RequestBody::ReclusterRequest: {
      const auto motions = frames(in.small(12));
      const auto nodes = ints(in.small(3));
      const std::uint8_t flags = in.next<std::uint8_t>();
      pr::ReclusterRequestBuilder r(b);
      r.add_motions(motions);
      r.add_region_nodes(nodes);
      r.add_min_length(in.small(8));
      if (flags & 1) r.add_preference_factor(in.next<double>());
      if (flags & 2) r.add_preference(in.next<double>());
      if (flags & 4) r.add_damping(in.next<double>());
      r.add_max_iter(in.small(300));
      r.add_convergence_iter(in.small(30));
      if (const pr::TreeRef* t = tree()) r.add_region_tree(t);
      return r.Finish().Union();
    }
    case pr::RequestBody::PosesRequest:
      return pr::CreatePosesRequest(b, frames(in.small(8))).Union();
    case pr::RequestBody::ClipRequest:
      return pr::CreateClipRequest(b, in.small(3), in.small(64), in.next<std::uint32_t>()).Union();
    case pr::RequestBody::TreeRequest:
      return pr::CreateTreeRequest(b, tree()).Union();
    case pr::RequestBody::StatsRequest:
      return pr::CreateStatsRequest(b).Union();
    default:
      return pr::CreateInfoRequest(b).Union();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static posetree::daemon::Workspace workspaces[2];
  static posetree::daemon::RequestStats stats;
  const posetree::daemon::Limits limits;
  if (size == 0) return 0;
  const bool levels = (data[0] & 2) != 0;
  posetree::daemon::Workspace& ws = workspaces[levels];
  if (data[0] & 1) {
    (void)posetree::daemon::handle_request(served(levels), data + 1, size - 1, limits, stats, ws);
    return 0;
  }
  Bytes in{data + 1, size - 1};
  const auto type = static_cast<pr::RequestBody>(in.next<std::uint8_t>() % 11);
  const auto omit = in.next<std::uint8_t>();
  fb::FlatBufferBuilder b;
  const fb::Offset<void> built = body(b, in, type, omit);
  const fb::Offset<void> payload = (omit & kOmitBody) ? fb::Offset<void>() : built;
  b.Finish(pr::CreateRequest(b, 1, 1, type, payload), pr::kRequestIdentifier);
  const auto handled = posetree::daemon::handle_request(served(levels), b.GetBufferPointer(),
                                                        b.GetSize(), limits, stats, ws);
  if (handled.size == 0) std::abort();  // every request gets a reply
  return 0;
}
