// The code review's findings on the request handlers (issue 21), each as the request or file
// state that broke them: absent bodies and queries, bytes changed under the mapping, windows that
// grow when resampled, unbounded Recluster work, and allocations that fail.
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include <catch2/catch.hpp>

#include "posetree/daemon/query_handler.h"
#include "posetree/daemon/served_index.h"
#include "posetree/encoder/codes.h"
#include "posetree/format/index_contents.h"
#include "test_support.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using posetree::daemon::HandledRequest;
using posetree::daemon::Limits;
using posetree::daemon::RequestStats;
using posetree::daemon::ServedIndex;
using posetree::daemon::Workspace;

constexpr const char* kTinyIndex = POSETREE_DAEMON_TEST_INDEX;

std::shared_ptr<const ServedIndex> load(const std::string& path) {
  auto loaded = ServedIndex::load(path);
  REQUIRE(loaded.ok());
  return loaded.value();
}

struct Answer {
  pr::StatusCode status;
  std::string message;
};

Answer answer(const ServedIndex& index, const fb::FlatBufferBuilder& b, const Limits& limits = {}) {
  static RequestStats stats;
  static Workspace ws;
  const HandledRequest handled =
      posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(), limits, stats, ws);
  const auto* response = fb::GetRoot<pr::Response>(handled.data);
  return {response->status(), response->message() ? response->message()->str() : ""};
}

// A request of `type` whose body is absent: the Verifier passes it (a union value is optional).
fb::FlatBufferBuilder bodiless(pr::RequestBody type) {
  fb::FlatBufferBuilder b;
  b.Finish(pr::CreateRequest(b, 7, 1, type, 0), pr::kRequestIdentifier);
  return b;
}

// Where section `type` starts in the file.
std::uint64_t section_offset(const std::string& path, posetree::SectionType type) {
  auto mapped = posetree::MappedIndex::open(path, false);
  REQUIRE(mapped.ok());
  for (const auto& s : mapped.value().sections())
    if (s.type == static_cast<std::uint32_t>(type)) return s.offset;
  FAIL("no such section");
  return 0;
}

void overwrite(const std::string& path, std::uint64_t offset, const void* bytes, std::size_t n) {
  const int fd = ::open(path.c_str(), O_WRONLY);
  REQUIRE(fd >= 0);
  REQUIRE(::pwrite(fd, bytes, n, static_cast<off_t>(offset)) == static_cast<ssize_t>(n));
  ::close(fd);
}

std::string temp_copy(const char* name) {
  const std::string path = posetree::test::make_temp_dir(name) + "/lib.ptree";
  std::filesystem::copy_file(kTinyIndex, path);
  return path;
}

}  // namespace

TEST_CASE("a request naming a body type without its body is Malformed, for every type") {
  const auto index = load(kTinyIndex);
  for (const auto type : {pr::RequestBody::CenterViewRequest, pr::RequestBody::RegionRequest,
                          pr::RequestBody::KnnRequest, pr::RequestBody::ReclusterRequest,
                          pr::RequestBody::PosesRequest, pr::RequestBody::ClipRequest}) {
    const fb::FlatBufferBuilder b = bodiless(type);
    CAPTURE(pr::EnumNameRequestBody(type), b.GetSize());
    const Answer a = answer(*index, b);
    CHECK(a.status == pr::StatusCode::Malformed);
    CHECK(a.message.find(pr::EnumNameRequestBody(type)) != std::string::npos);
    CHECK(a.message.find("body is absent") != std::string::npos);
  }
  // Bodies without fields ask the same question with or without the body.
  for (const auto type :
       {pr::RequestBody::InfoRequest, pr::RequestBody::TreeRequest, pr::RequestBody::StatsRequest})
    CHECK(answer(*index, bodiless(type)).status == pr::StatusCode::Ok);
}

TEST_CASE("a KNN request naming a query type without its query is Malformed") {
  const auto index = load(kTinyIndex);
  for (const auto type :
       {pr::KnnQuery::FrameQuery, pr::KnnQuery::CodeQuery, pr::KnnQuery::WindowQuery}) {
    fb::FlatBufferBuilder b;
    const auto knn = pr::CreateKnnRequest(b, type, 0, 5);
    b.Finish(pr::CreateRequest(b, 3, 1, pr::RequestBody::KnnRequest, knn.Union()),
             pr::kRequestIdentifier);
    CAPTURE(pr::EnumNameKnnQuery(type));
    const Answer a = answer(*index, b);
    CHECK(a.status == pr::StatusCode::Malformed);
    CHECK(a.message ==
          std::string("knn: query_type is ") + pr::EnumNameKnnQuery(type) + " but query is absent");
  }
}

TEST_CASE("KNN over codes that turned NaN under the mapping stays in bounds and ranks them last") {
  const std::string path = temp_copy("nan-codes");
  const auto index = load(path);
  const std::uint64_t codes = section_offset(path, posetree::SectionType::kCodes);
  // Every code but clip 1's becomes NaN after the checks at load, as a file copied in place would.
  const posetree::ClipView& kept = index->view().clips()[1];
  const auto nan_run = [&](std::int64_t first, std::int64_t end) {
    const std::vector<float> nan(static_cast<std::size_t>(end - first) * posetree::kCodeDimension,
                                 std::numeric_limits<float>::quiet_NaN());
    overwrite(path, codes + static_cast<std::uint64_t>(first) * posetree::kCodeDimension * 4,
              nan.data(), nan.size() * sizeof(float));
  };
  nan_run(0, kept.first_frame);
  nan_run(kept.first_frame + kept.frame_count, index->frame_count());
  REQUIRE(std::isnan(index->view().code(0)[0]));
  const auto finite = static_cast<std::uint32_t>(kept.frame_count);
  REQUIRE(finite < 1000);
  const std::int64_t query = index->view().clips()[1].first_frame + 5;
  const std::vector<float> code(index->view().code(query),
                                index->view().code(query) + posetree::kCodeDimension);
  fb::FlatBufferBuilder b;
  const auto q = pr::CreateCodeQuery(b, b.CreateVector(code)).Union();
  b.Finish(pr::CreateRequest(b, 1, 1, pr::RequestBody::KnnRequest,
                             pr::CreateKnnRequest(b, pr::KnnQuery::CodeQuery, q, 1000,
                                                  pr::Scope::Library, 0, 0, 1)
                                 .Union()),
           pr::kRequestIdentifier);
  static RequestStats stats;
  static Workspace ws;
  const HandledRequest handled = posetree::daemon::handle_request(*index, b.GetBufferPointer(),
                                                                  b.GetSize(), Limits{}, stats, ws);
  const auto* response = fb::GetRoot<pr::Response>(handled.data);
  REQUIRE(response->status() == pr::StatusCode::Ok);
  const auto* matches = response->body_as_KnnResponse()->matches();
  REQUIRE(matches->size() == 1000);
  CHECK(matches->Get(0)->clip() == 1);
  CHECK(matches->Get(0)->frame() == 5);
  CHECK(matches->Get(0)->distance() == 0.0f);
  // The finite distances come first and in order; the NaN codes follow at +inf.
  for (std::uint32_t i = 1; i < matches->size(); ++i) {
    CAPTURE(i);
    if (i < finite) {
      CHECK(matches->Get(i)->clip() == 1);
      CHECK(matches->Get(i)->distance() >= matches->Get(i - 1)->distance());
    } else {
      CHECK(matches->Get(i)->clip() != 1);
      CHECK(std::isinf(matches->Get(i)->distance()));
    }
  }
}

TEST_CASE("Tree refuses an exemplar frame changed under the mapping instead of reading past it") {
  const std::string path = temp_copy("bad-exemplar");
  const auto index = load(path);
  const std::int64_t far = std::int64_t{1} << 40;
  overwrite(path, section_offset(path, posetree::SectionType::kExemplars) + 8 * 3, &far, 8);
  const Answer a = answer(*index, bodiless(pr::RequestBody::TreeRequest));
  CHECK(a.status == pr::StatusCode::Internal);
  CHECK(a.message.find("exemplar 3 of level 0: frame 1099511627776 is not in the index") !=
        std::string::npos);
}

TEST_CASE("a window is bounded by its length after resampling, not before") {
  const auto index = load(kTinyIndex);
  const auto window = [&](std::uint32_t frames, float fps) {
    fb::FlatBufferBuilder b;
    std::vector<float> positions;
    for (std::uint32_t f = 0; f < frames; ++f) {
      const float* pose = index->view().pose(f % index->frame_count());
      positions.insert(positions.end(), pose, pose + posetree::kPoseFloats);
    }
    const auto q = pr::CreateWindowQuery(b, b.CreateVector(positions), fps).Union();
    b.Finish(pr::CreateRequest(b, 1, 1, pr::RequestBody::KnnRequest,
                               pr::CreateKnnRequest(b, pr::KnnQuery::WindowQuery, q, 5).Union()),
             pr::kRequestIdentifier);
    return b;
  };
  // 900 frames at 1 fps would be 26,971 frames at 30 fps.
  const Answer slow = answer(*index, window(900, 1.0f));
  CHECK(slow.status == pr::StatusCode::Oversized);
  CHECK(slow.message.find("is 26971 frames at 30 fps, more than 900") != std::string::npos);
  CHECK(answer(*index, window(31, 1.0f)).status == pr::StatusCode::Oversized);  // 901 frames
  CHECK(answer(*index, window(30, 1.0f)).status == pr::StatusCode::Ok);         // 871 frames
  CHECK(answer(*index, window(900, 30.0f)).status == pr::StatusCode::Ok);
  // A stream's window costs a KNN's order, so the front end may answer it as it answers a KNN;
  // a window over 64 KiB always goes to the pool.
  const fb::FlatBufferBuilder w = window(61, 30.0f);
  CHECK(posetree::daemon::request_cost(w.GetBufferPointer(), w.GetSize(), Limits{}) ==
        posetree::daemon::RequestCost::kMilliseconds);
  const fb::FlatBufferBuilder large = window(400, 30.0f);  // 76.8 KB of positions
  CHECK(posetree::daemon::request_cost(large.GetBufferPointer(), large.GetSize(), Limits{}) ==
        posetree::daemon::RequestCost::kUnbounded);
}

TEST_CASE("a window's centre code from its segment alone equals the whole stretch's") {
  const auto index = load(kTinyIndex);
  const posetree::encoder::EncoderModel<float>& model = *index->encoder();
  for (const int frames : {1, 61, 250, 700}) {
    CAPTURE(frames);
    const float* poses = index->view().pose(0);
    std::vector<float> all(static_cast<std::size_t>(frames) * posetree::kCodeDimension);
    posetree::encoder::EncodeWorkspace tape;
    REQUIRE(posetree::encoder::encode_stretch(model, poses, frames, all.data(), tape).ok());
    const int centre = frames / 2;
    auto segment = posetree::encoder::stretch_segment(model, frames, centre);
    REQUIRE(segment.ok());
    CHECK(segment.value().input_end - segment.value().input_begin <=
          model.config.segment + 2 * model.config.context);
    std::vector<float> code(posetree::kCodeDimension);
    REQUIRE(posetree::encoder::encode_segment_frame(model, poses, segment.value(), centre,
                                                    code.data(), tape)
                .ok());
    // Bit for bit on the baseline kernels; within float rounding on AVX2 + FMA, whose products
    // over a batch of runs add in another order than over one (encoder_isa_test.cpp).
    for (int i = 0; i < posetree::kCodeDimension; ++i) {
      const float whole = all[static_cast<std::size_t>(centre) * posetree::kCodeDimension + i];
      if (tape.isa() == posetree::encoder::Isa::kBaseline) {
        CHECK(code[i] == whole);
      } else {
        CHECK(code[i] == Approx(whole).margin(2e-5));
      }
    }
  }
}

TEST_CASE("Recluster's work is bounded by motions squared times iterations") {
  const auto index = load(kTinyIndex);
  const auto recluster = [&](std::uint32_t m, std::uint32_t max_iter, std::uint32_t convergence) {
    fb::FlatBufferBuilder b;
    std::vector<pr::FrameRef> motions;
    for (std::uint32_t i = 0; i < m; ++i) motions.emplace_back(i % 3, i % 37);
    const auto list = b.CreateVectorOfStructs(motions);
    pr::ReclusterRequestBuilder r(b);
    r.add_motions(list);
    r.add_max_iter(max_iter);
    r.add_convergence_iter(convergence);
    const auto body = r.Finish();
    b.Finish(pr::CreateRequest(b, 1, 1, pr::RequestBody::ReclusterRequest, body.Union()),
             pr::kRequestIdentifier);
    return b;
  };
  // 2000 motions, 2000 iterations and no early stopping: 8e9 updates, ten times the bound.
  const Answer flood = answer(*index, recluster(2000, 2000, 2000));
  CAPTURE(flood.message);
  CHECK(flood.status == pr::StatusCode::Oversized);
  CHECK(flood.message.find("2000 motions x 2000 iterations is 8000000000 updates") !=
        std::string::npos);
  CHECK(answer(*index, recluster(200, 2000, 2000)).status == pr::StatusCode::Ok);
  Limits tight;
  tight.max_recluster_work = 200ull * 200 * 100;
  CHECK(answer(*index, recluster(200, 101, 15), tight).status == pr::StatusCode::Oversized);
  CHECK(answer(*index, recluster(200, 100, 15), tight).status == pr::StatusCode::Ok);
}

TEST_CASE("an allocation that fails inside a handler is an Internal reply, not a dead daemon") {
  const auto index = load(kTinyIndex);
  // 5 million motions: AP's similarity matrix would need 200 TB, more than any address space.
  Limits loose;
  loose.max_message_bytes = 64u << 20;
  loose.max_list = 10000000;
  loose.max_recluster = 10000000;
  loose.max_recluster_work = std::numeric_limits<std::uint64_t>::max();
  fb::FlatBufferBuilder b;
  std::vector<pr::FrameRef> motions(5000000, pr::FrameRef(0, 1));
  const auto list = b.CreateVectorOfStructs(motions);
  pr::ReclusterRequestBuilder r(b);
  r.add_motions(list);
  const auto body = r.Finish();
  b.Finish(pr::CreateRequest(b, 1, 1, pr::RequestBody::ReclusterRequest, body.Union()),
           pr::kRequestIdentifier);
  Answer a{};
  REQUIRE_NOTHROW(a = answer(*index, b, loose));
  CHECK(a.status == pr::StatusCode::Internal);
  CHECK(a.message == "request: out of memory while answering");
  CHECK(answer(*index, bodiless(pr::RequestBody::InfoRequest)).status == pr::StatusCode::Ok);
}

TEST_CASE("a request at any address gets the answer it gets on an 8-byte boundary") {
  // ZeroMQ's zero-copy receive and C API callers hand over bytes wherever they lie; FlatBuffers
  // reads scalars in place (the fuzzer's UBSan found a misaligned load in GetRoot).
  const auto index = load(kTinyIndex);
  fb::FlatBufferBuilder b;
  std::vector<pr::FrameRef> motions;
  for (std::uint32_t i = 0; i < 9; ++i) motions.emplace_back(i % 3, 5 * i);
  const auto list = b.CreateVectorOfStructs(motions);
  pr::ReclusterRequestBuilder r(b);
  r.add_motions(list);
  r.add_preference_factor(0.7);  // a double: the request's widest scalar
  const auto body = r.Finish();
  b.Finish(pr::CreateRequest(b, 42, 1, pr::RequestBody::ReclusterRequest, body.Union(), 900),
           pr::kRequestIdentifier);
  static RequestStats stats;
  Workspace ws;
  const auto reply_at = [&](const std::uint8_t* bytes) {
    const HandledRequest handled =
        posetree::daemon::handle_request(*index, bytes, b.GetSize(), Limits{}, stats, ws);
    return std::vector<std::uint8_t>(handled.data, handled.data + handled.size);
  };
  const std::vector<std::uint8_t> want = reply_at(b.GetBufferPointer());
  REQUIRE(fb::GetRoot<pr::Response>(want.data())->status() == pr::StatusCode::Ok);
  std::vector<std::uint64_t> room(b.GetSize() / 8 + 2);
  for (std::size_t offset = 1; offset < 8; ++offset) {
    auto* at = reinterpret_cast<std::uint8_t*>(room.data()) + offset;
    std::memcpy(at, b.GetBufferPointer(), b.GetSize());
    CAPTURE(offset);
    CHECK(reply_at(at) == want);
    const posetree::daemon::RequestTraits traits =
        posetree::daemon::classify_request(at, b.GetSize(), Limits{});
    CHECK(traits.id == 42);
    CHECK(traits.timeout_ms == 900);
    CHECK(traits.cost == posetree::daemon::RequestCost::kUnbounded);
  }
}
