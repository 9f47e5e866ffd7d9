// Benchmark of `posetree-build index` (not a test): per-stage time and peak memory for the bundled
// sample and for one index of every distinct take of the shared CMU data, the file's size, and
// the time from process start to the index being mapped and checked (cheap open and deep verify,
// cold and warm page cache).
//
//   bench-index --posetree-build build/tools/posetree-build --work /tmp/bench-index
//       [--sample data] [--shared ../shared/data] [--preset default] [--sample-preset quick]
//       [--reuse] [--runs 5]
//
// Each data set NAME (sample, shared) is built into WORK/NAME.ptree with a fresh cache
// WORK/NAME.cache, its --json summary in WORK/NAME.json and its progress in WORK/NAME.log; the
// stage figures are the index command's own (its "[stage] S s, peak memory M MiB" lines).
// --reuse reports a data set from those three files where they exist instead of rebuilding it.
// `bench-index --open INDEX [--deep]` is the child whose start-to-checked time is measured.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "posetree/core/process_stats.h"
#include "posetree/core/result.h"
#include "posetree/format/index_contents.h"
#include "posetree/format/index_file.h"

extern char** environ;

namespace posetree {
namespace {

namespace fs = std::filesystem;

// The child: map and check one index, print the in-process times as JSON, exit 0 when it is valid.
int open_index(const std::string& path, bool deep) {
  const Stopwatch clock;
  Result<MappedIndex> index = MappedIndex::open(path, deep);
  const double mapped = clock.seconds();
  const auto fail = [](const Error& e) {
    return std::printf("%s\n", nlohmann::json{{"error", e.message}}.dump().c_str()), 1;
  };
  if (!index) return fail(index.error());
  Result<IndexView> view = IndexView::from(index.value());
  const double viewed = clock.seconds();
  if (!view) return fail(view.error());
  std::printf("{\"map_check_s\": %.6f, \"view_s\": %.6f, \"frames\": %lld}\n", mapped,
              viewed - mapped, static_cast<long long>(view.value().frame_count()));
  return 0;
}

struct Child {
  int status = -1;
  double seconds = 0;
  double peak_mib = 0;  // the child's peak resident set size
};

// Runs argv with stdout and stderr to the given files; wall time from spawn to exit.
Result<Child> spawn(const std::vector<std::string>& argv, const std::string& out,
                    const std::string& err) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const Stopwatch clock;
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return Error{argv[0] + ": cannot start: " + std::strerror(spawned)};
  Child c;
  rusage usage{};
  if (wait4(pid, &c.status, 0, &usage) != pid) return Error{argv[0] + ": wait failed"};
  c.seconds = clock.seconds();
  c.peak_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;
  return c;
}

// Drops the file's pages from the page cache, so the next open reads it from disk.
bool evict(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return false;
  fdatasync(fd);
  const bool ok = posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED) == 0;
  ::close(fd);
  return ok;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// One index of each distinct take of the shared data (its README): the AMC trials of subjects
// 01-03, and the Daz BVH trials except 02_01-02_04 and 03_01-03_02, which are the same takes as
// AMC trials. The Motionbuilder BVH files (bvh-mb) repeat AMC takes too and are left out.
Result<std::vector<std::string>> shared_inputs(const std::string& root) {
  std::vector<std::string> inputs;
  for (const char* subject : {"01", "02", "03"}) {
    const fs::path dir = fs::path(root) / "cmu" / "asf-amc" / subject;
    if (!fs::is_directory(dir)) return Error{dir.string() + ": no such folder"};
    inputs.push_back(dir.string());
  }
  const fs::path daz = fs::path(root) / "cmu" / "bvh-daz";
  std::error_code ec;
  std::vector<std::string> bvh;
  for (fs::recursive_directory_iterator it(daz, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string stem = it->path().stem().string();
    if (it->path().extension() != ".bvh") continue;
    if (stem == "02_01" || stem == "02_02" || stem == "02_03" || stem == "02_04" ||
        stem == "03_01" || stem == "03_02")
      continue;
    bvh.push_back(it->path().string());
  }
  if (ec) return Error{daz.string() + ": " + ec.message()};
  std::sort(bvh.begin(), bvh.end());
  inputs.insert(inputs.end(), bvh.begin(), bvh.end());
  return inputs;
}

struct Stage {
  std::string name;
  double seconds = 0, peak_mib = 0;
  bool process_so_far = false;
};

struct Built {
  std::string name, index;
  nlohmann::json summary;
  std::vector<Stage> stages;
  double wall_s = 0, peak_mib = 0;
  bool reused = false;
  std::string final_loss;
};

// The index command's own per-stage lines and its last reported training loss.
void parse_log(const std::string& log, Built& b) {
  static const std::regex stage(R"(\[(\w+)\] ([0-9.]+) s, peak memory ([0-9.]+) MiB( \(process)?)");
  static const std::regex loss(R"(epoch (\d+)/(\d+): loss ([0-9.eE+-]+))");
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, stage)) {
      b.stages.push_back({m[1], std::stod(m[2]), std::stod(m[3]), m[4].matched});
    } else if (std::regex_search(line, m, loss)) {
      b.final_loss =
          std::string(m[3]) + " (epoch " + std::string(m[1]) + "/" + std::string(m[2]) + ")";
    }
  }
}

Result<Built> build(const std::string& tool, const std::string& work, const std::string& name,
                    std::vector<std::string> inputs, const std::vector<std::string>& extra,
                    bool reuse) {
  Built b;
  b.name = name;
  b.index = work + "/" + name + ".ptree";
  const std::string json = work + "/" + name + ".json", log = work + "/" + name + ".log";
  if (reuse && fs::exists(b.index) && fs::exists(json) && fs::exists(log)) {
    b.reused = true;
  } else {
    std::error_code ec;
    fs::remove_all(work + "/" + name + ".cache", ec);
    std::vector<std::string> argv = {tool, "index"};
    argv.insert(argv.end(), inputs.begin(), inputs.end());
    argv.insert(argv.end(), {"--out", b.index, "--cache", work + "/" + name + ".cache", "--json"});
    argv.insert(argv.end(), extra.begin(), extra.end());
    std::fprintf(stderr, "building %s (%zu inputs; progress in %s) ...\n", name.c_str(),
                 inputs.size(), log.c_str());
    Result<Child> c = spawn(argv, json, log);
    if (!c) return c.error();
    if (c.value().status != 0) return Error{name + ": posetree-build index failed; see " + log};
    b.wall_s = c.value().seconds;
    b.peak_mib = c.value().peak_mib;
  }
  b.summary = nlohmann::json::parse(slurp(json), nullptr, false);
  if (b.summary.is_discarded()) return Error{json + ": not the index command's JSON summary"};
  // The command resets its high-water mark per stage, which lowers the child's ru_maxrss too;
  // the summary's peak is the maximum over its stages.
  if (b.reused) b.wall_s = b.summary.value("total_seconds", 0.0);
  b.peak_mib = std::max(b.peak_mib, b.summary.value("peak_rss_mib", 0.0));
  parse_log(slurp(log), b);
  return b;
}

struct Opening {
  double cold_s = 0, warm_s = 0;       // warm: the median of the runs
  double map_check_s = 0, view_s = 0;  // in process, medians of the warm runs
  bool cold_measured = false;
};

Result<Opening> time_open(const std::string& self, const std::string& index, bool deep, int runs,
                          const std::string& work) {
  std::vector<std::string> argv = {self, "--open", index};
  if (deep) argv.push_back("--deep");
  const std::string out = work + "/open.json", err = work + "/open.err";
  Opening o;
  o.cold_measured = evict(index);
  Result<Child> cold = spawn(argv, out, err);
  if (!cold) return cold.error();
  if (cold.value().status != 0) return Error{index + ": the index did not open: " + slurp(out)};
  o.cold_s = cold.value().seconds;
  std::vector<double> warm, map_check, view;
  for (int r = 0; r < runs; ++r) {
    Result<Child> c = spawn(argv, out, err);
    if (!c) return c.error();
    if (c.value().status != 0) return Error{index + ": the index did not open: " + slurp(out)};
    warm.push_back(c.value().seconds);
    const nlohmann::json j = nlohmann::json::parse(slurp(out), nullptr, false);
    if (!j.is_discarded()) {
      map_check.push_back(j.value("map_check_s", 0.0));
      view.push_back(j.value("view_s", 0.0));
    }
  }
  std::sort(warm.begin(), warm.end());
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  o.warm_s = warm[warm.size() / 2];
  o.map_check_s = median(map_check);
  o.view_s = median(view);
  return o;
}

int run(int argc, char** argv) {
  std::string tool, work, sample, shared, preset = "default", sample_preset = "quick";
  bool reuse = false;
  int runs = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (arg == "--posetree-build")
      tool = next();
    else if (arg == "--work")
      work = next();
    else if (arg == "--sample")
      sample = next();
    else if (arg == "--shared")
      shared = next();
    else if (arg == "--preset")
      preset = next();
    else if (arg == "--sample-preset")
      sample_preset = next();
    else if (arg == "--runs")
      runs = std::max(1, std::atoi(next().c_str()));
    else if (arg == "--reuse")
      reuse = true;
    else
      return std::fprintf(stderr, "bench-index: unknown argument %s\n", arg.c_str()), 2;
  }
  if (tool.empty() || work.empty() || (sample.empty() && shared.empty())) {
    std::fprintf(stderr,
                 "usage: bench-index --posetree-build PATH --work DIR [--sample data] "
                 "[--shared ../shared/data] [--preset default] [--sample-preset quick] [--reuse] "
                 "[--runs 5]\n");
    return 2;
  }
  std::error_code ec;
  fs::create_directories(work, ec);
  if (ec) return std::fprintf(stderr, "error: %s: %s\n", work.c_str(), ec.message().c_str()), 1;
  const std::string self = fs::canonical("/proc/self/exe", ec).string();
  if (ec) return std::fprintf(stderr, "error: cannot find this executable\n"), 1;

  std::vector<Built> built;
  if (!sample.empty()) {
    Result<Built> b = build(tool, work, "sample", {sample}, {"--preset", sample_preset}, reuse);
    if (!b) return std::fprintf(stderr, "error: %s\n", b.error().message.c_str()), 1;
    built.push_back(std::move(b.value()));
  }
  if (!shared.empty()) {
    Result<std::vector<std::string>> inputs = shared_inputs(shared);
    if (!inputs) return std::fprintf(stderr, "error: %s\n", inputs.error().message.c_str()), 1;
    // The BVH conversions open with an added T-pose frame; one source frame of an AMC take is
    // 1/120 s, so the same skip serves both.
    Result<Built> b = build(tool, work, "shared", inputs.value(),
                            {"--preset", preset, "--skip-frames", "1"}, reuse);
    if (!b) return std::fprintf(stderr, "error: %s\n", b.error().message.c_str()), 1;
    built.push_back(std::move(b.value()));
  }

  std::printf("## posetree-build index: per stage\n\n");
  std::printf(
      "| data set | frames | clips | exemplars | AP | stage | seconds | peak MiB | cache |\n");
  std::printf("|---|---:|---:|---:|---|---|---:|---:|---|\n");
  for (const Built& b : built) {
    const nlohmann::json& s = b.summary;
    const nlohmann::json cache = s.value("cache", nlohmann::json::object());
    for (const Stage& st : b.stages) {
      std::printf("| %s | %lld | %lld | %lld | %s | %s | %.2f | %.0f%s | %s |\n", b.name.c_str(),
                  s.value("frames", 0LL), s.value("clips", 0LL), s.value("exemplars", 0LL),
                  s.value("ap", std::string("?")).c_str(), st.name.c_str(), st.seconds, st.peak_mib,
                  st.process_so_far ? " (process so far)" : "",
                  cache.value(st.name, std::string("-")).c_str());
    }
    std::printf("| %s | | | | | **whole run** | %.1f | %.0f | %s |\n", b.name.c_str(), b.wall_s,
                b.peak_mib, b.reused ? "reused run" : "fresh cache");
  }
  std::printf(
      "\n## The file: size and process start to mapped and checked (median of %d warm"
      " runs; cold: page cache of the file dropped first)\n\n",
      runs);
  std::printf(
      "| data set | file MiB | cheap open, cold s | cheap open, warm s | in process: map + view s |"
      " deep verify, cold s | deep verify, warm s | in process: map + view s | final loss |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
  for (const Built& b : built) {
    Result<Opening> cheap = time_open(self, b.index, false, runs, work);
    Result<Opening> deep = time_open(self, b.index, true, runs, work);
    if (!cheap || !deep) {
      const std::string m = !cheap ? cheap.error().message : deep.error().message;
      return std::fprintf(stderr, "error: %s\n", m.c_str()), 1;
    }
    const auto cold = [](const Opening& o) {
      char text[32];
      std::snprintf(text, sizeof text, o.cold_measured ? "%.4f" : "%.4f (not evicted)", o.cold_s);
      return std::string(text);
    };
    std::printf("| %s | %.1f | %s | %.4f | %.4f + %.4f | %s | %.4f | %.4f + %.4f | %s |\n",
                b.name.c_str(), static_cast<double>(fs::file_size(b.index)) / (1 << 20),
                cold(cheap.value()).c_str(), cheap.value().warm_s, cheap.value().map_check_s,
                cheap.value().view_s, cold(deep.value()).c_str(), deep.value().warm_s,
                deep.value().map_check_s, deep.value().view_s,
                b.final_loss.empty() ? "-" : b.final_loss.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace posetree

int main(int argc, char** argv) {
  if (argc >= 3 && std::string(argv[1]) == "--open")
    return posetree::open_index(argv[2], argc >= 4 && std::string(argv[3]) == "--deep");
  return posetree::run(argc, argv);
}
