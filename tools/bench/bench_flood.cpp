// bench-flood: hostile load against a running posetreed, with one well-behaved client beside it.
// Scenario "never-read": P peers each send R requests (Tree or Clip) and never read a reply.
// Scenario "recluster": P peers each send R large Reclusters and read the answers.
// Prints the daemon's memory (Stats) before, at its peak and after, its refusal counters, and the
// well-behaved client's KNN latency (k = 30, by frame) during the flood.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <zmq.hpp>

#include "posetree/client/client.h"

namespace {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;
using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> finish(fb::FlatBufferBuilder& b, pr::RequestBody type,
                                 fb::Offset<void> body) {
  b.Finish(pr::CreateRequest(b, 1, 1, type, body), pr::kRequestIdentifier);
  return {b.GetBufferPointer(), b.GetBufferPointer() + b.GetSize()};
}

std::vector<std::uint8_t> flood_request(const std::string& type, std::uint32_t motions,
                                        const std::vector<std::uint32_t>& clip_frames) {
  fb::FlatBufferBuilder b;
  if (type == "tree")
    return finish(b, pr::RequestBody::TreeRequest, pr::CreateTreeRequest(b).Union());
  if (type == "clip")
    return finish(b, pr::RequestBody::ClipRequest, pr::CreateClipRequest(b, 0, 0).Union());
  std::vector<pr::FrameRef> list;
  for (std::uint32_t i = 0; i < motions; ++i) {
    const std::uint32_t c = i % static_cast<std::uint32_t>(clip_frames.size());
    list.emplace_back(c, (i * 7919u) % clip_frames[c]);
  }
  const auto refs = b.CreateVectorOfStructs(list);
  pr::ReclusterRequestBuilder r(b);
  r.add_motions(refs);
  const auto body = r.Finish().Union();
  return finish(b, pr::RequestBody::ReclusterRequest, body);
}

struct Memory {
  std::uint64_t rss = 0, peak = 0;
};

Memory memory(posetree::client::Client& client) {
  const posetree::client::Reply r = client.stats();
  if (!r.ok()) return {};
  return {r.body<pr::StatsResponse>()->rss_kib(), r.body<pr::StatsResponse>()->peak_rss_kib()};
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

int main(int argc, char** argv) {
  std::string endpoint = pr::kDefaultEndpoint;
  std::string scenario = "never-read";
  std::string type = "tree";
  int peers = 200;
  int requests = 2000;
  std::uint32_t motions = 2000;
  double seconds = 10;
  CLI::App app{"bench-flood: hostile peers against posetreed, a well-behaved client beside them"};
  app.add_option("--connect", endpoint)->capture_default_str();
  app.add_option("--scenario", scenario, "never-read or recluster")->capture_default_str();
  app.add_option("--type", type, "never-read: tree or clip")->capture_default_str();
  app.add_option("--peers", peers)->capture_default_str();
  app.add_option("--requests", requests, "per peer")->capture_default_str();
  app.add_option("--motions", motions, "recluster: motions a request")->capture_default_str();
  app.add_option("--seconds", seconds, "how long the good client measures")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  posetree::client::Client good(endpoint, 60000);
  const posetree::client::Reply info = good.info();
  if (!info.ok()) {
    std::fprintf(stderr, "bench-flood: %s\n", info.error().c_str());
    return 1;
  }
  std::vector<std::uint32_t> clip_frames;
  for (const auto* c : *info.body<pr::InfoResponse>()->clips())
    clip_frames.push_back(c->frame_count());
  const Memory before = memory(good);
  const std::vector<std::uint8_t> bytes =
      flood_request(scenario == "recluster" ? "recluster" : type, motions, clip_frames);

  zmq::context_t context(4);
  std::vector<zmq::socket_t> sockets;
  for (int p = 0; p < peers; ++p) {
    sockets.emplace_back(context, zmq::socket_type::dealer);
    sockets.back().set(zmq::sockopt::linger, 0);
    sockets.back().connect(endpoint);
  }
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> sent{0}, answered{0};
  std::thread flood([&] {
    for (int i = 0; i < requests && !done; ++i) {
      for (zmq::socket_t& s : sockets) {
        if (s.send(zmq::const_buffer(nullptr, 0),
                   zmq::send_flags::sndmore | zmq::send_flags::dontwait) &&
            s.send(zmq::const_buffer(bytes.data(), bytes.size()), zmq::send_flags::none))
          ++sent;
        if (scenario == "recluster") {  // these peers read: drain what came back
          zmq::message_t m;
          while (s.recv(m, zmq::recv_flags::dontwait))
            if (!m.more()) ++answered;
        }
      }
    }
  });

  std::mt19937_64 rng(1);
  std::vector<double> latencies;
  std::uint64_t errors = 0;
  Memory peak = before;
  posetree::client::KnnOptions options;
  options.k = 30;
  const auto start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - start).count() < seconds) {
    const std::uint32_t c = std::uniform_int_distribution<std::uint32_t>(
        0, static_cast<std::uint32_t>(clip_frames.size()) - 1)(rng);
    const std::uint32_t f =
        std::uniform_int_distribution<std::uint32_t>(0, clip_frames[c] - 1)(rng);
    const auto t0 = Clock::now();
    const posetree::client::Reply r = good.knn_frame(pr::FrameRef(c, f), options);
    latencies.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (!r.ok()) ++errors;
    if (latencies.size() % 50 == 0) {
      const Memory m = memory(good);
      peak.rss = std::max(peak.rss, m.rss);
      peak.peak = std::max(peak.peak, m.peak);
    }
  }
  done = true;
  flood.join();
  const posetree::client::Reply stats = good.stats();
  std::printf("scenario %s: %d peers x %d %s requests (%llu sent)\n", scenario.c_str(), peers,
              requests, scenario == "recluster" ? "recluster" : type.c_str(),
              static_cast<unsigned long long>(sent.load()));
  std::printf("daemon rss: before %.1f MiB, highest seen %.1f MiB, peak (VmHWM) %.1f MiB\n",
              before.rss / 1024.0, peak.rss / 1024.0, peak.peak / 1024.0);
  std::printf(
      "good client KNN k=30: %zu requests, %llu errors, p50 %.0f us, p99 %.0f us, max %.0f us\n",
      latencies.size(), static_cast<unsigned long long>(errors), percentile(latencies, 0.5),
      percentile(latencies, 0.99), percentile(latencies, 1.0));
  if (stats.ok()) {
    const auto* s = stats.body<pr::StatsResponse>();
    std::printf("daemon counters: busy %llu, expired %llu, dropped replies %llu\n",
                static_cast<unsigned long long>(s->busy()),
                static_cast<unsigned long long>(s->expired()),
                static_cast<unsigned long long>(s->dropped_replies()));
  }
  return 0;
}
