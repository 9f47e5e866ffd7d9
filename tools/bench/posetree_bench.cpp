// posetree-bench: a load generator for posetreed. C client threads send one request type as fast
// as each gets answers for S seconds; prints latency percentiles, throughput and daemon memory.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "posetree/client/client.h"

namespace {

namespace pr = posetree::protocol;
using posetree::client::Client;
using posetree::client::Reply;

// What the requests are drawn from: the index's clips, exemplars and tree nodes.
struct Library {
  std::vector<std::uint32_t> clip_frames;
  std::uint32_t exemplars = 0, nodes = 0;
  std::uint32_t window = 61;
};

struct Settings {
  std::string endpoint = pr::kDefaultEndpoint;
  std::string request = "knn";
  int clients = 1;
  double seconds = 10;
  std::uint32_t k = 30;
  std::uint32_t recluster_size = 200;
  int attempts = 1;  // Lazy Pirate sends per request (behind posetree-broker)
  int timeout_ms = 30000;
  bool json = false;
  std::string curve_server_public, curve_key;  // CURVE key files (posetree keygen)
  std::optional<posetree::client::CurveClientKeys> curve;
};

pr::FrameRef random_frame(const Library& lib, std::mt19937_64& rng) {
  // Uniform over frames, not clips: pick a clip by its length.
  std::uint64_t total = 0;
  for (const std::uint32_t f : lib.clip_frames) total += f;
  std::uint64_t pick = std::uniform_int_distribution<std::uint64_t>(0, total - 1)(rng);
  for (std::uint32_t c = 0; c < lib.clip_frames.size(); ++c) {
    if (pick < lib.clip_frames[c]) return pr::FrameRef(c, static_cast<std::uint32_t>(pick));
    pick -= lib.clip_frames[c];
  }
  return pr::FrameRef(0, 0);
}

// One request of the configured type with random arguments.
Reply send_one(Client& client, const Settings& s, const Library& lib, std::mt19937_64& rng,
               const std::vector<float>& window) {
  const auto uniform = [&](std::uint32_t n) {
    return std::uniform_int_distribution<std::uint32_t>(0, n - 1)(rng);
  };
  const std::string& t = s.request;
  if (t == "info") return client.info();
  if (t == "tree") return client.tree();
  if (t == "center") return client.center(static_cast<std::int32_t>(uniform(lib.exemplars)));
  if (t == "region") return client.region({static_cast<std::int32_t>(uniform(lib.nodes))});
  if (t == "knn") {
    posetree::client::KnnOptions o;
    o.k = s.k;
    return client.knn_frame(random_frame(lib, rng), o);
  }
  if (t == "knn-window") {
    posetree::client::KnnOptions o;
    o.k = s.k;
    return client.knn_window(window, 30.0f, o);
  }
  if (t == "recluster") {
    std::vector<pr::FrameRef> motions;
    for (std::uint32_t i = 0; i < s.recluster_size; ++i) motions.push_back(random_frame(lib, rng));
    return client.recluster_motions(motions, {});
  }
  if (t == "poses") {
    std::vector<pr::FrameRef> frames;
    for (int i = 0; i < 16; ++i) frames.push_back(random_frame(lib, rng));
    return client.poses(frames);
  }
  if (t == "clip") {
    const pr::FrameRef f = random_frame(lib, rng);
    return client.clip(f.clip(), f.frame(), 300);
  }
  return client.stats();
}

double percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto i = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1) + 0.5);
  return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  Settings s;
  CLI::App app{"posetree-bench: latency and throughput of posetreed under load"};
  app.add_option("--connect", s.endpoint, "The daemon's endpoint")->capture_default_str();
  app.add_option("--request", s.request,
                 "info, tree, center, region, knn, knn-window, recluster, poses, clip, stats")
      ->check(CLI::IsMember({"info", "tree", "center", "region", "knn", "knn-window", "recluster",
                             "poses", "clip", "stats"}))
      ->capture_default_str();
  app.add_option("--clients", s.clients, "Concurrent clients")->check(CLI::Range(1, 1024));
  app.add_option("--seconds", s.seconds, "How long")->check(CLI::Range(0.1, 86400.0));
  app.add_option("-k", s.k, "k of knn requests")->capture_default_str();
  app.add_option("--recluster-size", s.recluster_size, "Motions per recluster")
      ->capture_default_str();
  app.add_option("--timeout-ms", s.timeout_ms, "Each request's timeout, all attempts together")
      ->capture_default_str()
      ->check(CLI::Range(1, 3600000));
  app.add_option("--attempts", s.attempts,
                 "Sends of a request whose reply does not come (Lazy Pirate), within the timeout")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_flag("--json", s.json, "Print JSON");
  app.add_option("--curve-server-public", s.curve_server_public,
                 "The daemon's CURVE public-key file (posetree keygen)");
  app.add_option("--curve-key", s.curve_key, "This client's CURVE key-pair file");
  CLI11_PARSE(app, argc, argv);
  if (!s.curve_server_public.empty() || !s.curve_key.empty()) {
    std::string error;
    s.curve = posetree::client::read_curve_client_keys(s.curve_server_public, s.curve_key, error);
    if (!error.empty()) {
      std::fprintf(stderr, "posetree-bench: %s\n", error.c_str());
      return 2;
    }
  }

  Library lib;
  std::vector<float> window;
  double rss_before = 0;
  {
    Client probe(s.endpoint, 5000, s.curve);
    const Reply info = probe.info();
    if (!info.ok()) {
      std::fprintf(stderr, "posetree-bench: %s\n", info.error().c_str());
      return 2;
    }
    for (const pr::ClipInfo* c : *info.body<pr::InfoResponse>()->clips())
      lib.clip_frames.push_back(c->frame_count());
    lib.exemplars = info.body<pr::InfoResponse>()->exemplar_count();
    lib.window = info.body<pr::InfoResponse>()->window_frames();
    // Only center and region need the tree (a daemon under load may answer Busy).
    const Reply tree = probe.tree();
    if (tree.ok()) {
      lib.nodes = tree.body<pr::TreeResponse>()->node_count();
    } else if (s.request == "center" || s.request == "region") {
      std::fprintf(stderr, "posetree-bench: tree: %s\n", tree.error().c_str());
      return 2;
    }
    // A real window for knn-window: the library's own poses around a random frame.
    std::mt19937_64 rng(7);
    const pr::FrameRef centre = random_frame(lib, rng);
    const std::uint32_t start =
        centre.frame() > lib.window / 2 ? centre.frame() - lib.window / 2 : 0;
    const Reply clip = probe.clip(centre.clip(), start, lib.window);
    if (clip.ok()) {
      const auto* p = clip.body<pr::ClipResponse>()->positions();
      window.assign(p->begin(), p->end());
      while (window.size() < static_cast<std::size_t>(lib.window) * 48)  // short clip: repeat end
        window.insert(window.end(), window.end() - 48, window.end());
    }
    const Reply stats = probe.stats();
    if (stats.ok()) rss_before = stats.body<pr::StatsResponse>()->rss_kib() / 1024.0;
  }

  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> errors{0};
  std::atomic<std::uint64_t> retries{0};
  std::vector<std::vector<double>> latencies(static_cast<std::size_t>(s.clients));
  std::vector<std::string> first_error(static_cast<std::size_t>(s.clients));
  std::vector<std::thread> threads;
  const auto started = std::chrono::steady_clock::now();
  for (int c = 0; c < s.clients; ++c) {
    threads.emplace_back([&, c] {
      Client client(s.endpoint, s.timeout_ms, s.curve);
      client.set_attempts(s.attempts);
      std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(c));
      std::vector<double>& mine = latencies[static_cast<std::size_t>(c)];
      mine.reserve(1 << 20);
      while (!stop.load(std::memory_order_relaxed)) {
        const auto t0 = std::chrono::steady_clock::now();
        const Reply reply = send_one(client, s, lib, rng, window);
        const auto t1 = std::chrono::steady_clock::now();
        mine.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (!reply.ok()) {
          if (errors.fetch_add(1) == 0) first_error[static_cast<std::size_t>(c)] = reply.error();
        }
      }
      retries += client.retries();
    });
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(s.seconds));
  stop = true;
  for (std::thread& t : threads) t.join();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  std::vector<double> all;
  for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  std::sort(all.begin(), all.end());
  double rss_after = 0, peak = 0;
  {
    Client probe(s.endpoint, 5000, s.curve);
    const Reply stats = probe.stats();
    if (stats.ok()) {
      rss_after = stats.body<pr::StatsResponse>()->rss_kib() / 1024.0;
      peak = stats.body<pr::StatsResponse>()->peak_rss_kib() / 1024.0;
    }
  }
  std::string error_text;
  for (const std::string& e : first_error)
    if (!e.empty()) error_text = e;
  const nlohmann::json out = {{"request", s.request},
                              {"clients", s.clients},
                              {"seconds", elapsed},
                              {"requests", all.size()},
                              {"errors", errors.load()},
                              {"retries", retries.load()},
                              {"first_error", error_text},
                              {"throughput_per_s", static_cast<double>(all.size()) / elapsed},
                              {"p50_us", percentile(all, 0.50)},
                              {"p99_us", percentile(all, 0.99)},
                              {"p999_us", percentile(all, 0.999)},
                              {"max_us", all.empty() ? 0.0 : all.back()},
                              {"daemon_rss_mib_before", rss_before},
                              {"daemon_rss_mib_after", rss_after},
                              {"daemon_peak_rss_mib", peak}};
  if (s.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    std::printf(
        "%-10s clients %3d  %8zu requests in %.1f s  %9.0f/s  p50 %8.1f us  p99 %8.1f us  "
        "p99.9 %8.1f us  errors %llu  retries %llu  daemon RSS %.1f -> %.1f MiB\n",
        s.request.c_str(), s.clients, all.size(), elapsed,
        static_cast<double>(all.size()) / elapsed, percentile(all, 0.50), percentile(all, 0.99),
        percentile(all, 0.999), static_cast<unsigned long long>(errors.load()),
        static_cast<unsigned long long>(retries.load()), rss_before, rss_after);
    if (!error_text.empty()) std::printf("  first error: %s\n", error_text.c_str());
  }
  return errors.load() == 0 ? 0 : 1;
}
