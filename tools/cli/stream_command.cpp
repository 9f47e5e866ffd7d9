// posetree stream: replays a take as a stage streams it (frames at --rate, in real time) and
// prints the nearest motions of the latest window as they come; --streams S replays it S times
// at once, each on its own connection, and sums up latencies and drops.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "cli_common.h"
#include "posetree/client/live_stream.h"
#include "posetree/core/skeleton16.h"
#include "posetree/import/motion_importer.h"

namespace posetree::cli {
namespace {

struct StreamArgs {
  std::string file;
  double rate = 120;
  int every = 1;
  int streams = 1;
  int in_flight = posetree::client::StreamOptions().max_in_flight;
  bool quiet = false;
  bool raw_joints = false;  // send the file's own skeleton, for the daemon to map
  bool rate_given = false;
  std::string answers_csv;  // non-empty: every answer's arrival, frame and latency written here
  posetree::client::KnnOptions knn;
  FilterArgs filter;
};

// One answer as --answers-csv writes it.
struct AnswerTime {
  double arrived_s = 0;  // steady clock (CLOCK_MONOTONIC, as `perf record -k mono` stamps)
  std::uint64_t frame = 0;
  double latency_ms = 0;
};

// What one replay saw.
struct Replay {
  posetree::client::StreamCounters counters;
  std::vector<double> latencies_ms;
  std::vector<AnswerTime> answers;  // kept only for --answers-csv
  std::uint64_t own_best = 0;       // answers whose best match is a clip named as the take
  std::string first_best;           // the first answer's best clip
  std::string error;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

// The take as the stream sends it: 16-joint frames, or the source skeleton's own joints.
struct Take {
  std::vector<float> frames;  // frame_floats each
  std::size_t frame_floats = kPoseFloats;
  posetree::client::SourceSkeleton skeleton;  // empty: 16-joint frames
};

// Streams `take` at args.rate in real time on a connection of its own.
void replay(const Common& common, const StreamArgs& args, const ClipTable& clips, const Take& take,
            const std::string& name, int stream_id, std::mutex& print_lock, Replay& out) {
  std::unique_ptr<Client> client = connect(common);
  posetree::client::StreamOptions options;
  options.rate = args.rate;
  options.every = args.every;
  options.max_in_flight = args.in_flight;
  options.knn = args.knn;
  options.timeout_ms = common.timeout_ms;
  options.skeleton = take.skeleton;
  posetree::client::LiveStream stream(*client, options, clips.window, clips.fps);
  const auto report = [&](const posetree::client::StreamMatch& m, const std::string& error) {
    if (!error.empty()) {
      if (out.error.empty()) out.error = error;
      return;
    }
    out.latencies_ms.push_back(m.latency_ms);
    if (!args.answers_csv.empty()) {
      const std::chrono::duration<double> arrived =
          std::chrono::steady_clock::now().time_since_epoch();
      out.answers.push_back({arrived.count(), m.frame, m.latency_ms});
    }
    const auto* matches = m.knn->matches();
    if (matches->size() > 0) {
      const std::string best = clips.name(matches->Get(0)->clip());
      out.own_best += best == name;
      if (out.first_best.empty()) out.first_best = best;
    }
    if (args.quiet) return;
    std::string line = "frame " + std::to_string(m.frame);
    if (args.streams > 1) line = "stream " + std::to_string(stream_id) + " " + line;
    char text[96];
    for (const pr::Match* match : *matches) {
      std::snprintf(text, sizeof text, "  %s:%u %.4f", clips.name(match->clip()).c_str(),
                    match->frame(), match->distance());
      line += text;
    }
    std::snprintf(text, sizeof text, "  (%.2f ms)", m.latency_ms);
    const std::lock_guard<std::mutex> lock(print_lock);
    std::printf("%s%s\n", line.c_str(), text);
  };
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / args.rate));
  const std::size_t count = take.frames.size() / take.frame_floats;
  // Streams start apart, as performers' streams do, not in lockstep: their asks (every
  // args.every frames) spread evenly over the time between two asks of one stream.
  const Clock::time_point start =
      Clock::now() + period * args.every * stream_id / std::max(args.streams, 1);
  for (std::size_t f = 0; f < count; ++f) {
    const Clock::time_point due = start + period * static_cast<long>(f);
    // Replies are taken while waiting for the frame's time; then the frame goes in.
    for (Clock::time_point now = Clock::now(); now < due; now = Clock::now()) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(due - now);
      if (stream.awaiting()) {
        // Rounded up: a wait of 0 in the last millisecond before the frame would spin, taking
        // a core from the daemon just when its answers are late. A reply still ends the wait.
        stream.poll(
            static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(due - now).count()),
            report);
      } else if (left.count() > 0) {
        std::this_thread::sleep_for(left);
      } else {
        std::this_thread::sleep_until(due);
      }
    }
    stream.push(&take.frames[f * take.frame_floats]);
  }
  while (stream.awaiting()) stream.poll(common.timeout_ms, report);
  out.counters = stream.counters();
}

// The take imported at --rate (16 joints, as the library was), or with --raw-joints read as it
// is: its skeleton and frames at the file's own rate, which --rate must then match.
bool read_take(StreamArgs& args, Take& take) {
  ImportOptions io;
  if (!args.raw_joints) {
    io.target_fps = args.rate;  // the take as a stage would send it, frame by frame
    Result<ImportedClip> imported = import_clip(args.file, io);
    if (!imported) {
      std::fprintf(stderr, "posetree: %s\n", imported.error().message.c_str());
      return false;
    }
    take.frames = std::move(imported.value().poses);
    return true;
  }
  Result<RawClip> raw = read_raw_clip(args.file, io);
  if (!raw) {
    std::fprintf(stderr, "posetree: %s\n", raw.error().message.c_str());
    return false;
  }
  const RawClip& clip = raw.value();
  if (args.rate_given && std::abs(args.rate - clip.fps) > 1e-6 * clip.fps) {
    std::fprintf(stderr,
                 "posetree: stream --raw-joints sends %s's frames as they are, at its %g fps; "
                 "leave out --rate or give --rate %g\n",
                 args.file.c_str(), clip.fps, clip.fps);
    return false;
  }
  args.rate = clip.fps;
  take.frames.assign(clip.positions.begin(), clip.positions.end());
  take.frame_floats = 3 * clip.joint_count();
  take.skeleton.joint_names = clip.joint_names;
  take.skeleton.joint_parents.assign(clip.parents.begin(), clip.parents.end());
  for (const Eigen::Vector3d& p : clip.rest)
    take.skeleton.rest.insert(
        take.skeleton.rest.end(),
        {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  return true;
}

int run_stream(const Common& common, StreamArgs& args) {
  if (!(args.rate >= 1 && args.rate <= 1000) || args.every < 1 || args.streams < 1 ||
      args.streams > 256) {
    std::fprintf(stderr, "posetree: stream needs --rate 1..1000, --every >= 1, --streams 1..256\n");
    return 1;
  }
  ClipTable clips;
  int code = 0;
  if (!load_clips(*connect(common), clips, code)) return code;
  if (!parse_filter(args.filter, clips, args.knn.filter)) return 1;
  Take take;
  if (!read_take(args, take)) return 1;
  const std::string name = std::filesystem::path(args.file).stem().string();
  // Opened before the replay, so a path that cannot be written costs no run.
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> answers(nullptr, std::fclose);
  if (!args.answers_csv.empty()) {
    answers.reset(std::fopen(args.answers_csv.c_str(), "w"));
    if (!answers) {
      std::fprintf(stderr, "posetree: --answers-csv %s: cannot be written\n",
                   args.answers_csv.c_str());
      return 1;
    }
  }
  std::vector<Replay> replays(static_cast<std::size_t>(args.streams));
  std::mutex print_lock;
  std::vector<std::thread> threads;
  for (int s = 0; s < args.streams; ++s)
    threads.emplace_back(
        [&, s] { replay(common, args, clips, take, name, s, print_lock, replays[s]); });
  for (std::thread& t : threads) t.join();
  if (answers) {
    std::fprintf(answers.get(), "arrived_s,stream,frame,latency_ms\n");
    for (std::size_t s = 0; s < replays.size(); ++s) {
      for (const AnswerTime& a : replays[s].answers)
        std::fprintf(answers.get(), "%.6f,%zu,%llu,%.4f\n", a.arrived_s, s,
                     static_cast<unsigned long long>(a.frame), a.latency_ms);
    }
    if (std::fflush(answers.get()) != 0) {
      std::fprintf(stderr, "posetree: --answers-csv %s: write failed\n", args.answers_csv.c_str());
      return 1;
    }
  }
  posetree::client::StreamCounters total;
  std::vector<double> latencies;
  std::uint64_t own = 0;
  std::string error, first_best;
  bool firsts_own = true;
  for (const Replay& r : replays) {
    total.frames += r.counters.frames;
    total.asked += r.counters.asked;
    total.answered += r.counters.answered;
    total.dropped += r.counters.dropped;
    total.failed += r.counters.failed;
    total.stalls += r.counters.stalls;
    total.warming += r.counters.warming;
    latencies.insert(latencies.end(), r.latencies_ms.begin(), r.latencies_ms.end());
    own += r.own_best;
    firsts_own = firsts_own && r.first_best == name;
    if (first_best.empty()) first_best = r.first_best;
    if (error.empty()) error = r.error;
  }
  const json summary = {{"take", name},
                        {"streams", args.streams},
                        {"rate", args.rate},
                        {"every", args.every},
                        {"in_flight", args.in_flight},
                        {"frames", total.frames},
                        {"asked", total.asked},
                        {"answered", total.answered},
                        {"dropped", total.dropped},
                        {"failed", total.failed},
                        {"stalls", total.stalls},
                        {"warming", total.warming},
                        {"p50_ms", percentile(latencies, 0.50)},
                        {"p99_ms", percentile(latencies, 0.99)},
                        {"max_ms", percentile(latencies, 1.0)},
                        {"first_best", first_best},
                        {"every_first_best_is_the_take", firsts_own},
                        {"best_is_the_take", total.answered ? double(own) / total.answered : 0.0}};
  if (common.json) {
    print(summary);
  } else {
    std::fprintf(stderr,
                 "%d stream(s) of %s at %g fps, every %d: %llu frames, %llu asked, %llu "
                 "answered, %llu dropped, %llu failed; latency p50 %.2f ms, p99 %.2f ms; best "
                 "match is %s in %.1f %% of answers (first: %s)\n",
                 args.streams, name.c_str(), args.rate, args.every,
                 static_cast<unsigned long long>(total.frames),
                 static_cast<unsigned long long>(total.asked),
                 static_cast<unsigned long long>(total.answered),
                 static_cast<unsigned long long>(total.dropped),
                 static_cast<unsigned long long>(total.failed), summary["p50_ms"].get<double>(),
                 summary["p99_ms"].get<double>(), name.c_str(),
                 100 * summary["best_is_the_take"].get<double>(), first_best.c_str());
  }
  if (!error.empty()) std::fprintf(stderr, "posetree: first error: %s\n", error.c_str());
  return total.failed == 0 ? 0 : 1;
}

}  // namespace

void add_stream_command(CLI::App& app, const Common& common, int& exit_code) {
  auto* stream = app.add_subcommand(
      "stream", "Replay a take as a live stream: the latest window's matches, frame by frame");
  static StreamArgs args;
  args.knn.k = 3;  // a line per answer: the best few
  stream->add_option("--file", args.file, "The take (BVH, AMC, ...)")->required();
  stream->add_option("--rate", args.rate, "Frames per second sent")
      ->capture_default_str()
      ->each([](const std::string&) { args.rate_given = true; });
  stream->add_flag("--raw-joints", args.raw_joints,
                   "Send the file's own skeleton and frames (its rate), mapped by the daemon");
  stream->add_option("--every", args.every, "Ask every N frames")->capture_default_str();
  stream
      ->add_option("--in-flight", args.in_flight,
                   "Asks outstanding at once; beyond them one waits and newer ones replace it")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  stream->add_option("-k", args.knn.k, "Matches per answer")->capture_default_str();
  stream->add_option("--min-gap", args.knn.min_gap, "Frames between matches of one clip");
  stream->add_option("--streams", args.streams, "Replay it this many times at once")
      ->capture_default_str();
  stream->add_flag("--quiet", args.quiet, "Only the summary (stderr, or --json)");
  stream->add_option("--answers-csv", args.answers_csv,
                     "Write every answer's arrival (CLOCK_MONOTONIC seconds), stream, frame and "
                     "latency here, to line slow answers up with a trace");
  add_filter_options(stream, args.filter);
  stream->callback([&] { exit_code = run_stream(common, args); });
}

}  // namespace posetree::cli
