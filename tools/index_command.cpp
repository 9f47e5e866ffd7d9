#include "index_command.h"

#include <sys/sysinfo.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "encoder_presets.h"
#include "posetree/affinity_propagation.h"
#include "posetree/atomic_file.h"
#include "posetree/crc32.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/model_file.h"
#include "posetree/index_contents.h"
#include "posetree/motion_importer.h"
#include "posetree/npy.h"
#include "posetree/quartet_maxcut.h"
#include "posetree/sparse_affinity_propagation.h"
#include "process_stats.h"

namespace posetree {
namespace {

struct IndexArgs {
  std::vector<std::string> inputs;
  std::string out, model, cache, preset = "default";
  double fps = 30, delta = 0.2;
  std::size_t skip_frames = 0;
  bool skip_bad = false, json = false;
  bool dense = false;
  int sparse = 0;  // K of sparse AP's nearest-neighbour graph; 0: chosen by the pose count
  int neighbours = 30, epochs = 0, hidden = 0;
  double ratio = 1.2, decay = 0.95;
  long long max_quartets = 4'000'000;
  unsigned long long seed = 1;
};

// A stage's cache key: CRC-32s of the inputs' bytes and of the parameters' text, in hex.
std::string key(const std::string& parameters, const void* data, std::size_t size) {
  char text[32];
  std::snprintf(text, sizeof text, "%08x%08x", crc32(data, size),
                crc32(parameters.data(), parameters.size()));
  return text;
}

// Each stage's wall time and peak resident memory (its own where /proc allows resetting the
// high-water mark, else the process's so far), and the process's peak over all stages.
struct StageLog {
  nlohmann::json seconds, peak_mib;
  double process_peak_mib = 0;
  bool per_stage = true;
};

template <class F>
auto timed(const char* stage, StageLog& log, F&& f) {
  log.process_peak_mib = std::max(log.process_peak_mib, peak_rss_mib());
  log.per_stage = log.per_stage && reset_peak_rss();
  const Stopwatch clock;
  std::fprintf(stderr, "[%s] ...\n", stage);
  auto result = f();
  const double seconds = clock.seconds();
  const double stage_peak = log.per_stage ? peak_rss_since_reset_mib() : peak_rss_mib();
  log.process_peak_mib = std::max({log.process_peak_mib, stage_peak, peak_rss_mib()});
  log.seconds[stage] = seconds;
  log.peak_mib[stage] = stage_peak;
  std::fprintf(stderr, "[%s] %.2f s, peak memory %.0f MiB%s\n", stage, seconds, stage_peak,
               log.per_stage ? "" : " (process so far)");
  return result;
}

// Dense AP keeps S (4 B a pair) and gives scikit-learn's labels: all 25,932 distinct CMU frames
// take about 16 s and 2.9 GB. It still grows as n^2, so the automatic choice is dense up to this
// many poses (30k: about 3.5 GiB) and sparse over kAutoSparseK neighbours above it (a few hundred
// MiB at any n; ARI 0.98 against dense on the CMU frames).
constexpr std::int64_t kAutoDenseMaxPoses = 30'000;
constexpr int kAutoSparseK = 64;

// How AP runs: 0 for dense, else the K of sparse AP.
Result<int> ap_method(std::int64_t n, const IndexArgs& a) {
  if (a.sparse > 0) return a.sparse;
  struct sysinfo info {};
  sysinfo(&info);
  const std::uint64_t room = static_cast<std::uint64_t>(info.totalram) * info.mem_unit / 10 * 8;
  const bool fits = dense_ap_bytes(n, ApMessages::kDouble) <= room;
  if (a.dense) {
    if (fits) return 0;
    char text[160];
    std::snprintf(text, sizeof text,
                  "--dense: dense AP on %lld poses needs %.1f GiB, more than 80 %% of this "
                  "machine's memory; use --sparse K",
                  static_cast<long long>(n),
                  static_cast<double>(dense_ap_bytes(n, ApMessages::kDouble)) / (1 << 30));
    return Error{text};
  }
  return fits && n <= kAutoDenseMaxPoses ? 0 : kAutoSparseK;
}

std::string ap_method_name(int sparse_k) {
  return sparse_k > 0 ? "sparse K=" + std::to_string(sparse_k) : "dense";
}

Result<ApResult> abstraction(const PoseSet& set, const IndexArgs& a, int sparse_k) {
  ApOptions options;
  options.delta = a.delta;
  const std::int64_t n = set.frame_count();
  if (sparse_k == 0) {
    std::fprintf(stderr, "dense AP on %lld poses\n", static_cast<long long>(n));
    return abstract_poses(set.poses.data(), n, options, "poses");
  }
  std::fprintf(stderr, "sparse AP on %lld poses over %d nearest poses each\n",
               static_cast<long long>(n), sparse_k);
  return abstract_poses_sparse(set.poses.data(), n, sparse_k, options, "poses");
}

// AP labels from the cache when the poses and parameters are unchanged.
// The key holds the AP method: dense and sparse (or two K) give different labellings.
Result<ApResult> cached_abstraction(const PoseSet& set, const IndexArgs& a, int sparse_k,
                                    const std::string& dir, nlohmann::json& cache_log) {
  const std::string k = key("ap delta=" + std::to_string(a.delta) + " " + ap_method_name(sparse_k),
                            set.poses.data(), set.poses.size() * 4);
  const std::string path = dir + "/ap-" + k + ".npy";
  Result<NpyArray<std::int64_t>> hit = read_npy_i64(path);
  // A cache file is trusted only if it is a valid labelling: in range, exemplars label themselves.
  const auto valid = [](const std::vector<std::int64_t>& labels) {
    const auto n = static_cast<std::int64_t>(labels.size());
    return std::all_of(labels.begin(), labels.end(),
                       [&](std::int64_t l) { return l >= 0 && l < n && labels[l] == l; });
  };
  if (hit && hit.value().data.size() == set.poses.size() / kPoseFloats && valid(hit.value().data)) {
    cache_log["abstraction"] = "cached";
    ApResult r;
    r.labels = hit.value().data;
    r.exemplars = r.labels;
    std::sort(r.exemplars.begin(), r.exemplars.end());
    r.exemplars.erase(std::unique(r.exemplars.begin(), r.exemplars.end()), r.exemplars.end());
    return r;
  }
  Result<ApResult> r = abstraction(set, a, sparse_k);
  if (!r) return r;
  const std::int64_t n = static_cast<std::int64_t>(r.value().labels.size());
  if (Status s = write_npy_i64(path, {n}, r.value().labels.data()); !s) return s.error();
  cache_log["abstraction"] = "computed";
  return r;
}

Result<encoder::EncoderModel<float>> cached_encoder(const PoseSet& set, const IndexArgs& a,
                                                    const std::string& dir,
                                                    nlohmann::json& cache_log) {
  if (!a.model.empty()) {
    cache_log["encoder"] = "given";
    return encoder::read_model(a.model);
  }
  encoder::TrainOptions o = encoder_preset(a.preset);
  if (a.epochs > 0) o.epochs = a.epochs;
  if (a.hidden > 0) o.config.hidden = a.hidden;
  o.seed = a.seed;
  std::string clips;
  for (const ClipRecord& c : set.clips)
    clips += std::to_string(c.first_frame) + "+" + std::to_string(c.frame_count) + ";";
  const std::string parameters = clips + a.preset + " e" + std::to_string(o.epochs) + " h" +
                                 std::to_string(o.config.hidden) + " s" + std::to_string(o.seed);
  const std::string path =
      dir + "/encoder-" + key(parameters, set.poses.data(), set.poses.size() * 4) + ".bin";
  if (Result<encoder::EncoderModel<float>> hit = encoder::read_model(path); hit) {
    cache_log["encoder"] = "cached";
    return hit;
  }
  Result<encoder::EncoderModel<float>> model =
      encoder::train_encoder(set.poses.data(), set.frame_count(), clip_spans(set.clips), o,
                             [](const encoder::EpochReport& r) {
                               if (r.epoch == 1 || r.epoch == r.epochs || r.epoch % 10 == 0) {
                                 std::fprintf(stderr, "  epoch %d/%d: loss %.5f, %.2f s\n", r.epoch,
                                              r.epochs, r.loss, r.seconds);
                               }
                             });
  if (!model) return model;
  if (Status s = encoder::write_model(path, model.value()); !s) return s.error();
  cache_log["encoder"] = "trained";
  return model;
}

int run(const IndexArgs& a) {
  const Stopwatch clock;
  const auto fail = [](const std::string& m) {
    return std::fprintf(stderr, "error: %s\n", m.c_str()), 1;
  };
  if (a.preset != "quick" && a.preset != "default")
    return fail("--preset must be quick or default");
  const std::string dir = a.cache.empty() ? a.out + ".cache" : a.cache;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(dir + ": cannot create the cache folder: " + ec.message());
  StageLog timings;
  nlohmann::json cache_log;

  ImportOptions io;
  io.target_fps = a.fps;
  io.skip_frames = a.skip_frames;
  io.skip_bad = a.skip_bad;
  Result<ImportReport> report =
      timed("import", timings, [&] { return import_motions(a.inputs, io); });
  if (!report) return fail(report.error().message);
  for (const SkippedFile& s : report.value().skipped)
    std::fprintf(stderr, "skipped %s: %s\n", s.path.c_str(), s.reason.c_str());
  const PoseSet& set = report.value().poses;
  if (set.frame_count() < 4) return fail("an index needs at least 4 frames");

  const Result<int> method = ap_method(set.frame_count(), a);
  if (!method) return fail(method.error().message);
  const int sparse_k = method.value();
  Result<ApResult> ap = timed("abstraction", timings,
                              [&] { return cached_abstraction(set, a, sparse_k, dir, cache_log); });
  if (!ap) return fail(ap.error().message);
  IndexContents c;
  c.clips = set.clips;
  c.poses = set.poses;
  c.exemplars = ap.value().exemplars;
  if (c.exemplars.size() < 2) return fail("AP found fewer than 2 exemplars; lower --delta");
  for (std::int64_t label : ap.value().labels) {
    c.frame_cluster.push_back(static_cast<std::int32_t>(
        std::lower_bound(c.exemplars.begin(), c.exemplars.end(), label) - c.exemplars.begin()));
  }
  c.tree = timed("tree", timings, [&] {
    std::vector<const float*> ex;
    for (std::int64_t f : c.exemplars) ex.push_back(&c.poses[f * kPoseFloats]);
    QuartetOptions qo;
    qo.neighbours = a.neighbours;
    qo.ratio = a.ratio;
    qo.decay = a.decay;
    qo.max_per_type = a.max_quartets / kFeatureTypeCount;
    qo.seed = a.seed;
    MaxCutOptions mo;
    mo.seed = a.seed;
    return quartet_maxcut_tree(static_cast<int>(ex.size()), pose_quartets(ex, qo, nullptr), mo);
  });
  Result<encoder::EncoderModel<float>> model =
      timed("encoder", timings, [&] { return cached_encoder(set, a, dir, cache_log); });
  if (!model) return fail(model.error().message);
  Result<std::vector<float>> codes = timed("codes", timings, [&] {
    return encoder::encode_frames(model.value(), set.poses.data(), set.frame_count(), kPoseFloats,
                                  clip_spans(set.clips));
  });
  if (!codes) return fail(codes.error().message);
  if (model.value().config.code_dim != kCodeDimension)
    return fail("the encoder's codes are not 128-d");
  c.codes = std::move(codes.value());
  c.encoder = encoder::serialize_model(model.value());
  c.metadata_json = nlohmann::json{
      {"tool", "posetree-build"},
      {"tool_version", "0.1.0"},
      {"build_id", key(std::to_string(a.seed), c.poses.data(), c.poses.size() * 4)},
      {"fps", a.fps},
      {"skeleton", "posetree 16-joint model, standard bone lengths (README)"},
      {"frames", set.frame_count()},
      {"clips", set.clips.size()},
      {"exemplars", c.exemplars.size()},
      {"parameters",
       {{"delta", a.delta},
        {"ap", ap_method_name(sparse_k)},
        {"K", a.neighbours},
        {"ratio", a.ratio},
        {"decay", a.decay},
        {"max_quartets", a.max_quartets},
        {"preset", a.preset},
        {"seed",
         a.seed}}}}.dump();
  const Status written = timed("write", timings, [&]() -> Status {
    Result<std::vector<IndexSection>> sections = encode_contents(c);
    if (!sections) return sections.error();
    Result<std::string> bytes = encode_index(sections.value());
    if (!bytes) return bytes.error();
    // Never write an index this reader would refuse.
    Result<MappedIndex> check =
        MappedIndex::view(bytes.value().data(), bytes.value().size(), a.out, true);
    if (!check) return check.error();
    if (Result<IndexView> view = IndexView::from(check.value()); !view)
      return Error{"internal: " + view.error().message};
    return write_file_atomically(a.out, bytes.value());
  });
  if (!written) return fail(written.error().message);
  nlohmann::json summary = {{"out", a.out},
                            {"frames", set.frame_count()},
                            {"clips", set.clips.size()},
                            {"exemplars", c.exemplars.size()},
                            {"ap", ap_method_name(sparse_k)},
                            {"seconds", timings.seconds},
                            {"peak_rss_mib_per_stage", timings.peak_mib},
                            {"peak_rss_per_stage", timings.per_stage ? "stage" : "process so far"},
                            {"cache", cache_log},
                            {"total_seconds", clock.seconds()},
                            {"peak_rss_mib", std::max(timings.process_peak_mib, peak_rss_mib())}};
  if (a.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::printf("wrote %s: %lld frames, %zu clips, %zu exemplars in %.1f s\n", a.out.c_str(),
                static_cast<long long>(set.frame_count()), set.clips.size(), c.exemplars.size(),
                clock.seconds());
  }
  return 0;
}

}  // namespace

void add_index_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<IndexArgs>();
  CLI::App* cmd = app.add_subcommand("index", "Run the whole pipeline into one index file");
  cmd->add_option("inputs", a->inputs, "Motion files (.bvh, .amc) or folders")->required();
  cmd->add_option("--out", a->out, "The index file to write (atomically)")->required();
  cmd->add_option("--preset", a->preset, "quick (sample, tests) or default")->capture_default_str();
  cmd->add_option("--model", a->model, "Use this trained encoder instead of training one");
  cmd->add_option("--cache", a->cache, "Stage cache folder (default: OUT.cache)");
  cmd->add_option("--fps", a->fps, "Target frame rate")->capture_default_str();
  cmd->add_option("--skip-frames", a->skip_frames, "Drop this many leading frames of each clip");
  cmd->add_flag("--skip-bad", a->skip_bad, "Index the other files when one is bad");
  cmd->add_option("--delta", a->delta, "AP preference factor")->capture_default_str();
  CLI::Option* dense = cmd->add_flag(
      "--dense", a->dense, "Dense AP (default: dense up to 30000 poses, sparse with K = 64 above)");
  cmd->add_option("--sparse", a->sparse, "Sparse AP over each pose's K nearest poses")
      ->check(CLI::Range(1, 100000))
      ->excludes(dense);
  cmd->add_option("--K", a->neighbours, "Quartet neighbours")->capture_default_str();
  cmd->add_option("--ratio", a->ratio, "Quartet reliability ratio R")->capture_default_str();
  cmd->add_option("--decay", a->decay, "Quartet rank decay")->capture_default_str();
  cmd->add_option("--max-quartets", a->max_quartets, "Quartet cap")->capture_default_str();
  cmd->add_option("--epochs", a->epochs, "Encoder epochs (default: the preset's)");
  cmd->add_option("--hidden", a->hidden, "Encoder LSTM units (default: the preset's)");
  cmd->add_option("--seed", a->seed, "Seed of every stage")->capture_default_str();
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->callback([a, &exit_code]() { exit_code = run(*a); });
}

}  // namespace posetree
