// The daemon's hot paths do not allocate in the steady state (KNN's lists and the exact scan both):
// after one warm-up request per type,
// further requests of the same kinds make no heap allocation (operator new and malloc counted),
// except a raw window's pass through the encoder, which is held to its current 8.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "posetree/daemon/query_handler.h"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

// Eigen and C code call malloc directly: the link wraps those calls (-Wl,--wrap=...) to count them.
extern "C" {
void* __real_malloc(std::size_t size);
void* __real_calloc(std::size_t n, std::size_t size);
void* __real_realloc(void* p, std::size_t size);
int __real_posix_memalign(void** p, std::size_t alignment, std::size_t size);
void* __wrap_malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_malloc(size);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_realloc(p, size);
}
int __wrap_posix_memalign(void** p, std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_posix_memalign(p, alignment, size);
}
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;

int failures = 0;

void expect(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "FAILED: %s\n", what.c_str());
    ++failures;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s INDEX\n", argv[0]);
    return 2;
  }
  auto loaded = posetree::daemon::ServedIndex::load(argv[1]);
  if (!loaded) {
    std::fprintf(stderr, "%s\n", loaded.error().message.c_str());
    return 2;
  }
  const posetree::daemon::ServedIndex& index = *loaded.value();
  posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  posetree::daemon::Workspace ws;
  std::mt19937 rng(3);

  // Requests are built before counting: only the handler's own allocations are measured.
  const auto build = [&](auto make) {
    fb::FlatBufferBuilder b;
    b.Finish(make(b), pr::kRequestIdentifier);
    return std::vector<std::uint8_t>(b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize());
  };
  const auto frame_of = [&](std::uint32_t i) {
    const auto& clip = index.view().clips()[i % index.clip_count()];
    return pr::FrameRef(i % index.clip_count(),
                        static_cast<std::uint32_t>((i * 7919u) % clip.frame_count));
  };
  std::size_t longest = 0;
  for (std::size_t c = 0; c < index.view().clips().size(); ++c)
    if (index.view().clips()[c].frame_count > index.view().clips()[longest].frame_count)
      longest = c;
  if (index.view().clips()[longest].frame_count < 100) {
    std::fprintf(stderr, "%s: needs a clip of 100 frames or more\n", argv[1]);
    return 2;
  }
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> requests;
  for (std::uint32_t i = 0; i < 20; ++i) {
    requests.emplace_back("info", build([&](fb::FlatBufferBuilder& b) {
                            return pr::CreateRequest(b, i, 1, pr::RequestBody::InfoRequest,
                                                     pr::CreateInfoRequest(b).Union());
                          }));
    requests.emplace_back("tree", build([&](fb::FlatBufferBuilder& b) {
                            return pr::CreateRequest(b, i, 1, pr::RequestBody::TreeRequest,
                                                     pr::CreateTreeRequest(b).Union());
                          }));
    requests.emplace_back("center", build([&](fb::FlatBufferBuilder& b) {
                            const auto e =
                                static_cast<std::int32_t>(rng() % index.top_tree().leaf_count());
                            return pr::CreateRequest(b, i, 1, pr::RequestBody::CenterViewRequest,
                                                     pr::CreateCenterViewRequest(b, e).Union());
                          }));
    requests.emplace_back(
        "region", build([&](fb::FlatBufferBuilder& b) {
          const std::vector<int> nodes = {static_cast<int>(rng() % index.top_tree().node_count())};
          return pr::CreateRequest(b, i, 1, pr::RequestBody::RegionRequest,
                                   pr::CreateRegionRequest(b, b.CreateVector(nodes)).Union());
        }));
    requests.emplace_back("knn", build([&](fb::FlatBufferBuilder& b) {
                            const pr::FrameRef f = frame_of(i);
                            const auto q = pr::CreateFrameQuery(b, &f).Union();
                            return pr::CreateRequest(
                                b, i, 1, pr::RequestBody::KnnRequest,
                                pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, q, 30).Union());
                          }));
    requests.emplace_back("knn-exact", build([&](fb::FlatBufferBuilder& b) {
                            const pr::FrameRef f = frame_of(i + 5);
                            const auto q = pr::CreateFrameQuery(b, &f).Union();
                            return pr::CreateRequest(
                                b, i, 1, pr::RequestBody::KnnRequest,
                                pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, q, 30,
                                                     pr::Scope::Library, 0, 0, -1, true)
                                    .Union());
                          }));
    requests.emplace_back("knn-region", build([&](fb::FlatBufferBuilder& b) {
                            const pr::FrameRef f = frame_of(i + 3);
                            const auto q = pr::CreateFrameQuery(b, &f).Union();
                            const std::vector<int> nodes = {index.top_tree().root};
                            return pr::CreateRequest(
                                b, i, 1, pr::RequestBody::KnnRequest,
                                pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, q, 10,
                                                     pr::Scope::Region, b.CreateVector(nodes))
                                    .Union());
                          }));
    // Filters: one that keeps nearly every frame (the 8-bit copy's lists, marked frames), one
    // that keeps a few (their spans), and a region cut by one.
    for (const bool few : {false, true}) {
      requests.emplace_back(
          few ? "knn-filter-few" : "knn-filter-most", build([&](fb::FlatBufferBuilder& b) {
            const pr::FrameRef f = frame_of(i + 7);
            const auto q = pr::CreateFrameQuery(b, &f).Union();
            std::vector<pr::FrameRange> ranges = {
                {static_cast<std::uint32_t>(longest), 10 + i, 40 + i}};
            if (few)  // every other clip out, and the longest's frames from 60 + i on
              for (std::uint32_t c = 0; c < index.view().clips().size(); ++c)
                ranges.emplace_back(
                    c, c == longest ? 60 + i : 0u,
                    static_cast<std::uint32_t>(index.view().clips()[c].frame_count));
            const auto filter = pr::CreateFilter(b, 0, 0, b.CreateVectorOfStructs(ranges));
            return pr::CreateRequest(
                b, i, 1, pr::RequestBody::KnnRequest,
                pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, q, 30, pr::Scope::Library, 0, 0,
                                     -1, false, nullptr, filter)
                    .Union());
          }));
    }
    requests.emplace_back(
        "region-filter", build([&](fb::FlatBufferBuilder& b) {
          const std::vector<int> nodes = {index.top_tree().root};
          const std::vector<pr::FrameRange> ranges = {{static_cast<std::uint32_t>(longest), 5, 50}};
          const auto filter = pr::CreateFilter(b, 0, 0, b.CreateVectorOfStructs(ranges));
          return pr::CreateRequest(
              b, i, 1, pr::RequestBody::RegionRequest,
              pr::CreateRegionRequest(b, b.CreateVector(nodes), 1, 10000, nullptr, filter).Union());
        }));
    requests.emplace_back(
        "knn-window", build([&](fb::FlatBufferBuilder& b) {
          std::vector<float> window;
          const auto& clip = index.view().clips()[longest];
          const std::int64_t centre = clip.first_frame + 40 + (i * 13) % (clip.frame_count - 80);
          for (std::int64_t f = centre - 30; f <= centre + 30; ++f)
            window.insert(window.end(), index.view().pose(f), index.view().pose(f) + 48);
          const auto q = pr::CreateWindowQuery(b, b.CreateVector(window), 30).Union();
          return pr::CreateRequest(
              b, i, 1, pr::RequestBody::KnnRequest,
              pr::CreateKnnRequest(b, pr::KnnQuery::WindowQuery, q, 30).Union());
        }));
    requests.emplace_back("poses", build([&](fb::FlatBufferBuilder& b) {
                            std::vector<pr::FrameRef> frames = {frame_of(i), frame_of(i + 1)};
                            return pr::CreateRequest(
                                b, i, 1, pr::RequestBody::PosesRequest,
                                pr::CreatePosesRequest(b, b.CreateVectorOfStructs(frames)).Union());
                          }));
    requests.emplace_back("clip", build([&](fb::FlatBufferBuilder& b) {
                            return pr::CreateRequest(
                                b, i, 1, pr::RequestBody::ClipRequest,
                                pr::CreateClipRequest(b, i % index.clip_count(), 0, 30).Union());
                          }));
    if (index.level_count() > 1) {
      // A group of level 1 and one of the top level's groups, in turn.
      const int level = i % 2 == 0 ? 1 : index.level_count() - 1;
      const pr::TreeRef ref(static_cast<std::uint32_t>(level),
                            static_cast<std::uint32_t>(rng() % index.level_size(level)));
      const int leaves =
          index.group_tree(level, static_cast<std::int32_t>(ref.node())).leaf_count();
      requests.emplace_back("group-tree", build([&](fb::FlatBufferBuilder& b) {
                              return pr::CreateRequest(b, i, 1, pr::RequestBody::TreeRequest,
                                                       pr::CreateTreeRequest(b, &ref).Union());
                            }));
      requests.emplace_back(
          "group-center", build([&](fb::FlatBufferBuilder& b) {
            return pr::CreateRequest(
                b, i, 1, pr::RequestBody::CenterViewRequest,
                pr::CreateCenterViewRequest(b, static_cast<int>(rng() % leaves), &ref).Union());
          }));
      requests.emplace_back(
          "group-region", build([&](fb::FlatBufferBuilder& b) {
            const std::vector<int> nodes = {static_cast<int>(rng() % leaves)};
            return pr::CreateRequest(
                b, i, 1, pr::RequestBody::RegionRequest,
                pr::CreateRegionRequest(b, b.CreateVector(nodes), 1, 10000, &ref).Union());
          }));
    }
    requests.emplace_back("error", build([&](fb::FlatBufferBuilder& b) {
                            return pr::CreateRequest(b, i, 1, pr::RequestBody::CenterViewRequest,
                                                     pr::CreateCenterViewRequest(b, -5).Union());
                          }));
  }
  if (index.view().code_lists() == nullptr) {
    std::fprintf(stderr, "%s: needs KNN's lists (posetree-build index --knn-lists-min-frames)\n",
                 argv[1]);
    return 2;
  }
  const std::size_t per_round = requests.size() / 20;
  // Warm-up: the first round sizes every buffer.
  for (std::size_t r = 0; r < per_round; ++r) {
    const auto& [name, bytes] = requests[r];
    const auto handled =
        posetree::daemon::handle_request(index, bytes.data(), bytes.size(), limits, stats, ws);
    expect((handled.status == pr::StatusCode::Ok) == (name != "error"), name + " warm-up status");
  }
  for (std::size_t r = per_round; r < requests.size(); ++r) {
    const auto& [name, bytes] = requests[r];
    const std::uint64_t before = g_allocations.load();
    const auto handled =
        posetree::daemon::handle_request(index, bytes.data(), bytes.size(), limits, stats, ws);
    const std::uint64_t made = g_allocations.load() - before;
    expect((handled.status == pr::StatusCode::Ok) == (name != "error"), name + " status");
    // A raw window runs the encoder's forward pass: its segment list, batch pointers and
    // Eigen's GEMM packing buffers make 8 small allocations; everything else makes none.
    const std::uint64_t allowed = name == "knn-window" ? 8 : 0;
    expect(made <= allowed, name + " request " + std::to_string(r / per_round) + " allocated " +
                                std::to_string(made) + " times");
  }
  std::printf("%zu requests checked, %d failures\n", requests.size() - per_round, failures);
  return failures == 0 ? 0 : 1;
}
