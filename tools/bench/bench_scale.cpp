// bench-scale: a large index served. Load time (deep check and tables), in-process handler
// latency of Info/Tree/CenterView/Region on every level of the hierarchy, and KNN k = 30 over
// loopback against a running posetreed: one client's p50/p99, then the throughput of N clients.
// tools/bench/bench_scale.sh builds the library and the index and starts the daemon (not a test).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "posetree/client/client.h"
#include "posetree/core/process_stats.h"
#include "posetree/daemon/query_handler.h"

namespace {

namespace pr = posetree::protocol;
namespace fb = flatbuffers;
using posetree::daemon::ServedIndex;
using Clock = std::chrono::steady_clock;

struct Percentiles {
  double p50 = 0, p99 = 0, max = 0;
};

Percentiles percentiles(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  const auto at = [&](double q) { return us[static_cast<std::size_t>(q * (us.size() - 1))]; };
  return {at(0.5), at(0.99), us.back()};
}

double micros_since(Clock::time_point t) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t).count();
}

// A random tree of `level` (the top tree when level is the top), as a request's TreeRef.
struct TreeChoice {
  bool top = true;
  pr::TreeRef ref;
  const posetree::daemon::ServedTree* tree = nullptr;
};

TreeChoice pick_tree(const ServedIndex& index, int level, std::mt19937_64& rng) {
  TreeChoice c;
  if (level == index.level_count()) {
    c.tree = &index.top_tree();
    return c;
  }
  const auto node = static_cast<std::int32_t>(
      std::uniform_int_distribution<std::int64_t>(0, index.level_size(level) - 1)(rng));
  c.top = false;
  c.ref = pr::TreeRef(static_cast<std::uint32_t>(level), static_cast<std::uint32_t>(node));
  c.tree = &index.group_tree(level, node);
  return c;
}

// Handler latency of one request type on trees of `level` (level_count(): the top tree).
Percentiles handler_latency(const ServedIndex& index, const std::string& type, int level,
                            int requests, posetree::daemon::Workspace& ws) {
  const posetree::daemon::Limits limits;
  posetree::daemon::RequestStats stats;
  std::mt19937_64 rng(static_cast<unsigned>(level * 31 + type.size()));
  fb::FlatBufferBuilder b;
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(requests));
  for (int i = 0; i < requests; ++i) {
    const TreeChoice t = pick_tree(index, level, rng);
    const pr::TreeRef* ref = t.top ? nullptr : &t.ref;
    const auto any = [&](int n) {
      return static_cast<std::int32_t>(std::uniform_int_distribution<int>(0, n - 1)(rng));
    };
    b.Clear();
    pr::RequestBody kind = pr::RequestBody::InfoRequest;
    fb::Offset<void> body;
    if (type == "tree") {
      kind = pr::RequestBody::TreeRequest;
      body = pr::CreateTreeRequest(b, ref).Union();
    } else if (type == "center") {
      kind = pr::RequestBody::CenterViewRequest;
      body = pr::CreateCenterViewRequest(b, any(t.tree->leaf_count()), ref).Union();
    } else if (type == "region") {
      kind = pr::RequestBody::RegionRequest;
      const std::int32_t leaf = any(t.tree->leaf_count());  // a leaf: everything below it
      body = pr::CreateRegionRequest(b, b.CreateVector(&leaf, 1), 1, 10000, ref).Union();
    } else {
      body = pr::CreateInfoRequest(b).Union();
    }
    b.Finish(pr::CreateRequest(b, 1, pr::kProtocolVersion, kind, body), pr::kRequestIdentifier);
    const auto start = Clock::now();
    const auto handled = posetree::daemon::handle_request(index, b.GetBufferPointer(), b.GetSize(),
                                                          limits, stats, ws);
    us.push_back(micros_since(start));
    if (handled.status != pr::StatusCode::Ok) {
      std::fprintf(stderr, "%s on level %d: status %d: %s\n", type.c_str(), level,
                   static_cast<int>(handled.status), ws.message);
      std::exit(1);
    }
  }
  return percentiles(std::move(us));
}

pr::FrameRef random_frame(const ServedIndex& index, std::mt19937_64& rng) {
  const std::int64_t frame =
      std::uniform_int_distribution<std::int64_t>(0, index.frame_count() - 1)(rng);
  const std::int32_t clip = index.clip_of(frame);
  return pr::FrameRef(static_cast<std::uint32_t>(clip),
                      static_cast<std::uint32_t>(frame - index.first_frame(clip)));
}

}  // namespace

int main(int argc, char** argv) {
  std::string index_path, endpoint;
  int requests = 5000, knn_requests = 3000, clients = 8;
  double seconds = 10;
  CLI::App app{"bench-scale: a large index's load time, handlers per level, KNN over loopback"};
  app.add_option("index", index_path, "The index file")->required();
  app.add_option("--connect", endpoint, "A posetreed serving the same index (skip: no KNN run)");
  app.add_option("--requests", requests, "Handler requests per type and level")
      ->capture_default_str();
  app.add_option("--knn-requests", knn_requests, "KNN requests of the single client")
      ->capture_default_str();
  app.add_option("--clients", clients, "Clients of the throughput run")->capture_default_str();
  app.add_option("--seconds", seconds, "Length of the throughput run")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const auto load_start = Clock::now();
  auto loaded = ServedIndex::load(index_path);
  const double load_s = micros_since(load_start) / 1e6;
  if (!loaded) return std::fprintf(stderr, "%s\n", loaded.error().message.c_str()), 1;
  const ServedIndex& index = *loaded.value();
  std::printf("%s: %lld frames, %d levels (exemplars:", index_path.c_str(),
              static_cast<long long>(index.frame_count()), index.level_count());
  for (int k = 0; k < index.level_count(); ++k)
    std::printf(" %lld", static_cast<long long>(index.level_size(k)));
  std::printf("), top tree %d leaves, largest tree %d leaves\n", index.top_tree().leaf_count(),
              index.max_tree_leaves());
  std::printf("load (map, deep check of every checksum, tables): %.2f s, peak RSS %.0f MiB\n",
              load_s, posetree::peak_rss_mib());

  auto ws = std::make_unique<posetree::daemon::Workspace>();
  std::printf("\nhandlers in process, one thread, %d requests each (microseconds)\n", requests);
  std::printf("  %-8s %-22s %9s %9s %9s\n", "request", "tree", "p50", "p99", "max");
  const Percentiles info = handler_latency(index, "info", index.level_count(), requests, *ws);
  std::printf("  %-8s %-22s %9.1f %9.1f %9.1f\n", "info", "-", info.p50, info.p99, info.max);
  for (const std::string type : {"tree", "center", "region"}) {
    for (int level = index.level_count(); level >= 1; --level) {
      const Percentiles p = handler_latency(index, type, level, requests, *ws);
      const std::string which =
          level == index.level_count() ? "top" : "groups of level " + std::to_string(level);
      std::printf("  %-8s %-22s %9.1f %9.1f %9.1f\n", type.c_str(), which.c_str(), p.p50, p.p99,
                  p.max);
    }
  }
  if (endpoint.empty()) return 0;

  // KNN k = 30 by frame over loopback: one client, then `clients` at once.
  std::mt19937_64 rng(7);
  posetree::client::KnnOptions knn;
  knn.k = 30;
  {
    posetree::client::Client client(endpoint, 5000);
    std::vector<double> us;
    for (int i = 0; i < knn_requests + 100; ++i) {
      const pr::FrameRef f = random_frame(index, rng);
      const auto start = Clock::now();
      const posetree::client::Reply r = client.knn_frame(f, knn);
      const double t = micros_since(start);
      if (!r.ok()) return std::fprintf(stderr, "knn: %s\n", r.error().c_str()), 1;
      if (i >= 100) us.push_back(t);  // the first hundred warm the daemon's pages
    }
    const Percentiles p = percentiles(us);
    std::printf(
        "\nKNN k=30 over loopback, 1 client, %d requests: p50 %.1f us, p99 %.1f us, max "
        "%.1f us\n",
        knn_requests, p.p50, p.p99, p.max);
  }
  std::atomic<long long> answered{0}, failed{0};
  std::vector<std::vector<double>> per_client(static_cast<std::size_t>(clients));
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      posetree::client::Client client(endpoint, 5000);
      std::mt19937_64 own(static_cast<unsigned>(100 + c));
      while (Clock::now() < until) {
        const pr::FrameRef f = random_frame(index, own);
        const auto start = Clock::now();
        const posetree::client::Reply r = client.knn_frame(f, knn);
        per_client[static_cast<std::size_t>(c)].push_back(micros_since(start));
        (r.ok() ? answered : failed).fetch_add(1);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  std::vector<double> all;
  for (const auto& v : per_client) all.insert(all.end(), v.begin(), v.end());
  const Percentiles p = percentiles(all);
  std::printf(
      "KNN k=30 over loopback, %d clients for %.0f s: %.0f answered/s, %lld failed, p50 "
      "%.1f us, p99 %.1f us\n",
      clients, seconds, static_cast<double>(answered.load()) / seconds, failed.load(), p.p50,
      p.p99);
  return failed.load() == 0 ? 0 : 1;
}
