// bench-handlers: the daemon's answer time per request type without sockets: handle_request on
// one thread over the mapped index, random arguments, p50/p99/p99.9 and the mean (not a test).
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "posetree/core/skeleton16.h"
#include "posetree/daemon/query_handler.h"

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;
using posetree::daemon::ServedIndex;

// A filter keeping the first `keep` of every clip's frames (at 1, all but the library's last
// frame, so that there is a filter): excluded ranges, which any index takes.
fb::Offset<pr::Filter> keep_filter(const ServedIndex& index, double keep,
                                   fb::FlatBufferBuilder& b) {
  std::vector<pr::FrameRange> ranges;
  for (std::int32_t c = 0; c < index.clip_count(); ++c) {
    const auto frames = static_cast<std::uint32_t>(index.view().clips()[c].frame_count);
    const auto kept = std::max<std::uint32_t>(
        1, static_cast<std::uint32_t>(std::ceil(keep * static_cast<double>(frames))));
    if (kept < frames) ranges.emplace_back(static_cast<std::uint32_t>(c), kept, frames);
  }
  if (ranges.empty()) {
    const auto last = static_cast<std::uint32_t>(index.clip_count() - 1);
    const auto frames = static_cast<std::uint32_t>(index.view().clips()[last].frame_count);
    ranges.emplace_back(last, frames - 1, frames);
  }
  return pr::CreateFilter(b, 0, 0, b.CreateVectorOfStructs(ranges));
}

// One request of `type` with random arguments, finished into `b`; knn-filter's filter keeps
// `keep` of the frames.
void build_request(const std::string& type, const ServedIndex& index, std::uint32_t k, double keep,
                   std::mt19937_64& rng, fb::FlatBufferBuilder& b) {
  b.Clear();
  const auto uniform = [&](std::int64_t n) {
    return std::uniform_int_distribution<std::int64_t>(0, n - 1)(rng);
  };
  fb::Offset<void> body;
  pr::RequestBody kind = pr::RequestBody::InfoRequest;
  if (type == "tree") {
    kind = pr::RequestBody::TreeRequest;
    body = pr::CreateTreeRequest(b).Union();
  } else if (type == "center") {
    kind = pr::RequestBody::CenterViewRequest;
    body = pr::CreateCenterViewRequest(
               b, static_cast<std::int32_t>(uniform(index.top_tree().leaf_count())))
               .Union();
  } else if (type == "region") {
    kind = pr::RequestBody::RegionRequest;
    const std::int32_t node = static_cast<std::int32_t>(uniform(index.view().tree().node_count));
    body = pr::CreateRegionRequest(b, b.CreateVector(&node, 1)).Union();
  } else if (type == "knn" || type == "knn-exact" || type == "knn-filter") {
    kind = pr::RequestBody::KnnRequest;
    const std::int64_t frame = uniform(index.frame_count());
    const std::int32_t clip = index.clip_of(frame);
    const pr::FrameRef ref(static_cast<std::uint32_t>(clip),
                           static_cast<std::uint32_t>(frame - index.first_frame(clip)));
    const auto filter = type == "knn-filter" ? keep_filter(index, keep, b) : 0;
    body =
        pr::CreateKnnRequest(b, pr::KnnQuery::FrameQuery, pr::CreateFrameQuery(b, &ref).Union(), k,
                             pr::Scope::Library, 0, 0, -1, type == "knn-exact", nullptr, filter)
            .Union();
  } else if (type == "window" || type == "window-joints") {
    // A raw 61-frame window of a random clip (its poses, at the index's rate): encoded, then KNN;
    // window-joints sends it as a source skeleton's joints (Mixamo-like names the daemon maps).
    kind = pr::RequestBody::KnnRequest;
    std::int64_t frame = uniform(index.frame_count());
    const std::int32_t clip = index.clip_of(frame);
    const std::int64_t first = index.first_frame(clip);
    const std::int64_t last = first + index.view().clips()[clip].frame_count - 1;
    std::vector<float> window;
    for (std::int64_t f = frame - 30; f <= frame + 30; ++f) {
      const float* pose = index.view().pose(std::clamp(f, first, last));
      window.insert(window.end(), pose, pose + 48);
    }
    static const std::vector<std::string> kNames = {
        "Hips",     "Spine",      "Neck",         "Head",      "LeftArm",   "LeftForeArm",
        "LeftHand", "RightArm",   "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg",
        "LeftFoot", "RightUpLeg", "RightLeg",     "RightFoot"};
    const auto positions = b.CreateVector(window);
    const auto names = type == "window" ? 0 : b.CreateVectorOfStrings(kNames);
    const auto parents =
        type == "window" ? 0 : b.CreateVector(posetree::kJointParent.data(), kNames.size());
    const auto q =
        pr::CreateWindowQuery(b, positions, static_cast<float>(index.fps()), names, parents)
            .Union();
    body = pr::CreateKnnRequest(b, pr::KnnQuery::WindowQuery, q, k).Union();
  } else {
    body = pr::CreateInfoRequest(b).Union();
  }
  b.Finish(pr::CreateRequest(b, 1, pr::kProtocolVersion, kind, body), pr::kRequestIdentifier);
}

// Microseconds on the wall clock or on this thread's CPU clock.
double now_us(const std::string& clock) {
  timespec t{};
  clock_gettime(clock == "cpu" ? CLOCK_THREAD_CPUTIME_ID : CLOCK_MONOTONIC, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

}  // namespace

int main(int argc, char** argv) {
  std::string index_path;
  std::vector<std::string> types = {"info", "tree", "center", "region", "knn"};
  int requests = 5000;
  std::uint32_t k = 30;
  std::string clock = "wall";
  CLI::App app{"bench-handlers: answer time of posetreed's handlers, without sockets"};
  app.add_option("index", index_path, "The index file")->required();
  std::vector<double> keeps = {1.0, 0.1, 0.01};
  app.add_option("--types", types,
                 "info, tree, center, region, knn, knn-exact, knn-filter (once per --keep), "
                 "window (a raw window), window-joints (one as a skeleton's joints)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--requests", requests, "Requests per type")->check(CLI::Range(1, 10000000));
  app.add_option("-k", k, "k of knn requests")->capture_default_str();
  app.add_option("--keep", keeps, "knn-filter: shares of every clip's frames its filters keep")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--clock", clock,
                 "wall, or cpu: the thread's CPU time, which preemption by other work on a "
                 "shared machine leaves out")
      ->check(CLI::IsMember({"wall", "cpu"}))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  auto loaded = ServedIndex::load(index_path);
  if (!loaded) return std::fprintf(stderr, "%s\n", loaded.error().message.c_str()), 1;
  const ServedIndex& index = *loaded.value();
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  auto ws = std::make_unique<posetree::daemon::Workspace>();
  fb::FlatBufferBuilder b;
  std::mt19937_64 rng(1);
  std::printf("%lld frames, %d exemplars, %s clock\n", static_cast<long long>(index.frame_count()),
              index.exemplar_count(), clock.c_str());
  std::vector<std::pair<std::string, double>> runs;  // knn-filter once per share kept
  for (const std::string& type : types) {
    if (type != "knn-filter") runs.emplace_back(type, 1.0);
    if (type == "knn-filter")
      for (const double keep : keeps) runs.emplace_back(type, keep);
  }
  for (const auto& [type, keep] : runs) {
    std::vector<double> us;
    std::uint64_t candidates = 0;
    us.reserve(static_cast<std::size_t>(requests));
    int errors = 0;
    for (int r = 0; r < requests + 50; ++r) {  // the first 50 warm the caches
      build_request(type, index, k, keep, rng, b);
      const double start = now_us(clock);
      const auto handled =
          handle_request(index, b.GetBufferPointer(), b.GetSize(), limits, stats, *ws);
      const double t = now_us(clock) - start;
      if (handled.status != pr::StatusCode::Ok) ++errors;
      if (r >= 50) us.push_back(t);
      const auto* knn = fb::GetRoot<pr::Response>(handled.data)->body_as_KnnResponse();
      if (r >= 50 && knn != nullptr) candidates += knn->candidates();
    }
    std::sort(us.begin(), us.end());
    double mean = 0;
    for (const double t : us) mean += t / static_cast<double>(us.size());
    const auto at = [&](double q) {
      return us[std::min(us.size() - 1,
                         static_cast<std::size_t>(q * static_cast<double>(us.size())))];
    };
    const std::string name =
        type == "knn-filter" ? type + " " + std::to_string(keep * 100).substr(0, 5) + "%" : type;
    std::printf(
        "%-7s %6d requests  mean %8.1f us  p50 %8.1f us  p99 %8.1f us  p99.9 %8.1f us  "
        "errors %d",
        name.c_str(), requests, mean, at(0.5), at(0.99), at(0.999), errors);
    if (candidates > 0)
      std::printf("  candidates %.0f", static_cast<double>(candidates) / requests);
    std::printf("\n");
  }
  return 0;
}
