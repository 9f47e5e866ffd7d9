// bench-capi: the C API's in-process latency per request type (libposetree.so, as an engine
// calls it) beside the daemon's handler alone (handle_request) on the same arguments, alternating
// the two per request so that both see the same machine; p50/p99/p99.9 (not a test).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "posetree.h"
#include "posetree/daemon/query_handler.h"

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;

struct Timings {
  std::vector<double> capi, handler;
  int errors = 0;
};

double at(std::vector<double>& us, double q) {
  std::sort(us.begin(), us.end());
  return us[std::min(us.size() - 1, static_cast<std::size_t>(q * static_cast<double>(us.size())))];
}

template <class F>
double time_us(F&& f) {
  const auto start = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
      .count();
}

// The buffers and state one request type's C call and handler request share.
struct Bench {
  posetree_index* capi = nullptr;
  const posetree::daemon::ServedIndex* index = nullptr;
  posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  std::unique_ptr<posetree::daemon::Workspace> ws = std::make_unique<posetree::daemon::Workspace>();
  fb::FlatBufferBuilder b{1 << 16};
  posetree_info info{};
  posetree_tree tree{};
  std::vector<posetree_match> matches = std::vector<posetree_match>(1000);
  std::vector<float> code = std::vector<float>(128);
  std::vector<std::uint16_t> counts;
  std::vector<posetree_segment> segments = std::vector<posetree_segment>(100000);
  std::vector<std::int32_t> exemplars;
  std::vector<float> positions = std::vector<float>(300 * 48);
  std::vector<float> window;
  std::vector<posetree_frame_ref> frames;
  std::vector<std::uint32_t> labels = std::vector<std::uint32_t>(2000);
  std::vector<posetree_frame_ref> motions_out = std::vector<posetree_frame_ref>(2000);
  std::vector<std::uint32_t> cluster_exemplars = std::vector<std::uint32_t>(2000);

  bool handler(pr::RequestBody type, fb::Offset<void> body) {
    b.Finish(pr::CreateRequest(b, 1, pr::kProtocolVersion, type, body), pr::kRequestIdentifier);
    return posetree::daemon::handle_request(*index, b.GetBufferPointer(), b.GetSize(), limits,
                                            stats, *ws)
               .status == pr::StatusCode::Ok;
  }
};

posetree_frame_ref random_frame(const Bench& bench, std::mt19937_64& rng) {
  const std::int64_t f =
      std::uniform_int_distribution<std::int64_t>(0, bench.index->frame_count() - 1)(rng);
  const std::int32_t clip = bench.index->clip_of(f);
  return {static_cast<std::uint32_t>(clip),
          static_cast<std::uint32_t>(f - bench.index->first_frame(clip))};
}

// One request of `type` with random arguments, through the C API and through the handler.
void run_one(const std::string& type, Bench& s, std::uint32_t k, std::uint32_t recluster_size,
             std::mt19937_64& rng, Timings& t) {
  const auto uniform = [&](std::uint32_t n) {
    return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(rng);
  };
  bool capi_ok = true, handler_ok = true;
  s.b.Clear();
  if (type == "tree") {
    t.capi.push_back(
        time_us([&] { capi_ok = posetree_get_tree(s.capi, nullptr, &s.tree) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      handler_ok = s.handler(pr::RequestBody::TreeRequest, pr::CreateTreeRequest(s.b).Union());
    }));
  } else if (type == "center") {
    posetree_center_request q;
    posetree_center_request_init(&q);
    q.exemplar = static_cast<std::int32_t>(uniform(s.info.exemplar_count));
    posetree_center_result r;
    posetree_center_result_init(&r);
    r.edge_counts = s.counts.data();
    r.edge_count_capacity = s.counts.size();
    t.capi.push_back(
        time_us([&] { capi_ok = posetree_center_view(s.capi, &q, &r) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      handler_ok = s.handler(pr::RequestBody::CenterViewRequest,
                             pr::CreateCenterViewRequest(s.b, q.exemplar).Union());
    }));
  } else if (type == "region") {
    const std::int32_t node = static_cast<std::int32_t>(uniform(s.tree.node_count));
    posetree_region_request q;
    posetree_region_request_init(&q);
    q.nodes = &node;
    q.node_count = 1;
    posetree_region_result r;
    posetree_region_result_init(&r);
    r.segments = s.segments.data();
    r.segment_capacity = s.segments.size();
    r.exemplars = s.exemplars.data();
    r.exemplar_capacity = s.exemplars.size();
    t.capi.push_back(time_us([&] { capi_ok = posetree_region(s.capi, &q, &r) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      handler_ok = s.handler(pr::RequestBody::RegionRequest,
                             pr::CreateRegionRequest(s.b, s.b.CreateVector(&node, 1)).Union());
    }));
  } else if (type == "knn" || type == "knn-window") {
    posetree_knn_request q;
    posetree_knn_request_init(&q);
    q.k = k;
    q.frame = random_frame(s, rng);
    if (type == "knn-window") {
      // A window of the library around a random frame, its ends padded by repetition.
      const auto& clip = s.index->view().clips()[q.frame.clip];
      s.window.clear();
      const std::int64_t half = s.info.window_frames / 2;
      for (std::int64_t f = q.frame.frame - half; f <= q.frame.frame + half; ++f) {
        const std::int64_t at_f = std::clamp<std::int64_t>(f, 0, clip.frame_count - 1);
        const float* pose = s.index->view().pose(clip.first_frame + at_f);
        s.window.insert(s.window.end(), pose, pose + 48);
      }
      q.query = POSETREE_KNN_WINDOW;
      q.window = s.window.data();
      q.window_frames = s.window.size() / 48;
    }
    posetree_knn_result r;
    posetree_knn_result_init(&r);
    r.matches = s.matches.data();
    r.match_capacity = s.matches.size();
    r.query_code = s.code.data();
    r.query_code_capacity = s.code.size();
    t.capi.push_back(time_us([&] { capi_ok = posetree_knn(s.capi, &q, &r) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      const pr::FrameRef ref(q.frame.clip, q.frame.frame);
      const auto query = type == "knn"
                             ? pr::CreateFrameQuery(s.b, &ref).Union()
                             : pr::CreateWindowQuery(s.b, s.b.CreateVector(s.window), 30).Union();
      handler_ok = s.handler(
          pr::RequestBody::KnnRequest,
          pr::CreateKnnRequest(
              s.b, type == "knn" ? pr::KnnQuery::FrameQuery : pr::KnnQuery::WindowQuery, query, k)
              .Union());
    }));
  } else if (type == "poses" || type == "recluster") {
    const std::uint32_t n = type == "poses" ? 16 : recluster_size;
    s.frames.clear();
    for (std::uint32_t i = 0; i < n; ++i) s.frames.push_back(random_frame(s, rng));
    std::vector<pr::FrameRef> refs;
    for (const auto& f : s.frames) refs.emplace_back(f.clip, f.frame);
    if (type == "poses") {
      posetree_poses_request q;
      posetree_poses_request_init(&q);
      q.frames = s.frames.data();
      q.frame_count = s.frames.size();
      posetree_positions_result r;
      posetree_positions_result_init(&r);
      r.positions = s.positions.data();
      r.position_capacity = s.positions.size();
      t.capi.push_back(time_us([&] { capi_ok = posetree_poses(s.capi, &q, &r) == POSETREE_OK; }));
      t.handler.push_back(time_us([&] {
        handler_ok =
            s.handler(pr::RequestBody::PosesRequest,
                      pr::CreatePosesRequest(s.b, s.b.CreateVectorOfStructs(refs)).Union());
      }));
    } else {
      posetree_recluster_request q;
      posetree_recluster_request_init(&q);
      q.motions = s.frames.data();
      q.motion_count = s.frames.size();
      posetree_recluster_result r;
      posetree_recluster_result_init(&r);
      r.motions = s.motions_out.data();
      r.labels = s.labels.data();
      r.motion_capacity = s.motions_out.size();
      r.cluster_exemplars = s.cluster_exemplars.data();
      r.cluster_capacity = s.cluster_exemplars.size();
      t.capi.push_back(
          time_us([&] { capi_ok = posetree_recluster(s.capi, &q, &r) == POSETREE_OK; }));
      t.handler.push_back(time_us([&] {
        handler_ok =
            s.handler(pr::RequestBody::ReclusterRequest,
                      pr::CreateReclusterRequest(s.b, s.b.CreateVectorOfStructs(refs)).Union());
      }));
    }
  } else if (type == "clip") {
    const posetree_frame_ref f = random_frame(s, rng);
    posetree_clip_request q;
    posetree_clip_request_init(&q);
    q.clip = f.clip;
    q.start = f.frame;
    q.count = 300;
    posetree_positions_result r;
    posetree_positions_result_init(&r);
    r.positions = s.positions.data();
    r.position_capacity = s.positions.size();
    t.capi.push_back(time_us([&] { capi_ok = posetree_clip(s.capi, &q, &r) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      handler_ok = s.handler(pr::RequestBody::ClipRequest,
                             pr::CreateClipRequest(s.b, f.clip, f.frame, 300).Union());
    }));
  } else {
    t.capi.push_back(time_us([&] { capi_ok = posetree_get_info(s.capi, &s.info) == POSETREE_OK; }));
    t.handler.push_back(time_us([&] {
      handler_ok = s.handler(pr::RequestBody::InfoRequest, pr::CreateInfoRequest(s.b).Union());
    }));
  }
  if (!capi_ok || !handler_ok) ++t.errors;
}

}  // namespace

int main(int argc, char** argv) {
  std::string index_path;
  std::vector<std::string> types = {"tree",       "center", "region", "knn",
                                    "knn-window", "poses",  "clip",   "recluster"};
  int requests = 5000;
  std::uint32_t k = 30, recluster_size = 200;  // as posetree-bench
  CLI::App app{"bench-capi: the C API in process beside the daemon's handler alone"};
  app.add_option("index", index_path, "The index file")->required();
  app.add_option("--types", types,
                 "info, tree, center, region, knn, knn-window, poses, clip, "
                 "recluster")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--requests", requests, "Requests per type")->check(CLI::Range(1, 10000000));
  app.add_option("-k", k, "k of knn requests")->capture_default_str();
  app.add_option("--recluster-size", recluster_size, "Motions per recluster")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  Bench s;
  posetree_open_options options;
  posetree_open_options_init(&options);
  options.max_concurrent_queries = 1;
  if (posetree_open(index_path.c_str(), &options, &s.capi) != POSETREE_OK)
    return std::fprintf(stderr, "%s\n", posetree_last_message()), 1;
  auto loaded = posetree::daemon::ServedIndex::load(index_path);
  if (!loaded) return std::fprintf(stderr, "%s\n", loaded.error().message.c_str()), 1;
  s.index = loaded.value().get();
  posetree_info_init(&s.info);
  posetree_get_info(s.capi, &s.info);
  posetree_tree_init(&s.tree);
  posetree_get_tree(s.capi, nullptr, &s.tree);
  s.counts.resize(s.info.exemplar_count);
  s.exemplars.resize(s.info.exemplar_count);
  std::printf("%llu frames, %u exemplars; k %u; us per request, C API | handler alone\n",
              static_cast<unsigned long long>(s.info.frame_count), s.info.exemplar_count, k);
  std::mt19937_64 rng(1);
  for (const std::string& type : types) {
    Timings t;
    const int n = type == "recluster" ? std::max(1, requests / 50) : requests;
    for (int r = 0; r < n + 50; ++r) {  // the first 50 warm the caches and the workspaces
      run_one(type, s, k, recluster_size, rng, t);
      if (r < 50) {
        t.capi.clear();
        t.handler.clear();
      }
    }
    std::printf(
        "%-10s %6d requests  C API p50 %8.1f p99 %8.1f p99.9 %8.1f  |  handler p50 %8.1f "
        "p99 %8.1f p99.9 %8.1f  errors %d\n",
        type.c_str(), n, at(t.capi, 0.5), at(t.capi, 0.99), at(t.capi, 0.999), at(t.handler, 0.5),
        at(t.handler, 0.99), at(t.handler, 0.999), t.errors);
  }
  posetree_close(s.capi);
  return 0;
}
