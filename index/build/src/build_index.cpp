#include "posetree/build/build_index.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "abstraction_stage.h"
#include "build_ranks.h"
#include "encoder_stage.h"
#include "hierarchy_stage.h"
#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/build/clip_tags_file.h"
#include "posetree/build/code_quantizer.h"
#include "posetree/build/mirrored_clips.h"
#include "posetree/core/atomic_file.h"
#include "posetree/core/process_stats.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/model_file.h"
#include "posetree/encoder/presets.h"
#include "posetree/format/index_contents.h"
#include "posetree/tree/tree_progress.h"
#include "stage_cache.h"
#include "tree_stage.h"

namespace posetree {

const char* posetree_version() {
  return POSETREE_VERSION;
}

namespace {

using build_detail::all_ok;
using build_detail::ap_method;
using build_detail::ap_method_name;
using build_detail::clip_starts;
using build_detail::normalization_key;
using build_detail::ranks_of;
using build_detail::say;

// Each stage's wall time and peak resident memory (its own where /proc allows resetting the
// high-water mark, else the process's so far), and the process's peak over all stages.
template <class F>
auto timed(const char* stage, const BuildOptions& a, BuildReport& log, F&& f) {
  log.peak_mib = std::max(log.peak_mib, peak_rss_mib());
  log.per_stage_peaks = log.per_stage_peaks && reset_peak_rss();
  const Stopwatch clock;
  say(a, "[%s] ...\n", stage);
  auto result = f();
  const double seconds = clock.seconds();
  const double stage_peak = log.per_stage_peaks ? peak_rss_since_reset_mib() : peak_rss_mib();
  log.peak_mib = std::max({log.peak_mib, stage_peak, peak_rss_mib()});
  log.stages[stage] = StageTiming{seconds, stage_peak};
  say(a, "[%s] %.2f s, peak memory %.0f MiB%s\n", stage, seconds, stage_peak,
      log.per_stage_peaks ? "" : " (process so far)");
  return result;
}

// Exemplars per level, level 0 first.
std::vector<std::size_t> level_sizes(const IndexContents& c) {
  std::vector<std::size_t> sizes = {c.exemplars.size()};
  for (const IndexLevel& l : c.levels) sizes.push_back(l.exemplars.size());
  return sizes;
}

// The tree over the exemplars, or the levels above them when there are more than max_leaves.
Status tree_stages(IndexContents& c, bool levels, std::int64_t k, const BuildOptions& a,
                   const std::string& dir, BuildReport& built) {
  if (levels) {
    say(a, "%lld exemplars, more than --max-leaves %lld: levels above them\n",
        static_cast<long long>(k), static_cast<long long>(a.max_leaves));
    return timed("hierarchy", a, built,
                 [&] { return build_detail::hierarchy_stage(c, a, dir, built.cache); });
  }
  Result<UnrootedTree> tree =
      timed("tree", a, built, [&] { return build_detail::tree_stage(c, a, dir, built.cache); });
  if (!tree) return tree.error();
  c.tree = std::move(tree.value());
  return Ok{};
}

// Rank 0's model on every rank (its serialized bytes, gathered: the others send none).
Result<encoder::EncoderModel<float>> shared_model(RankExchange& ex,
                                                  const encoder::EncoderModel<float>* mine) {
  const std::string bytes = mine ? encoder::serialize_model(*mine) : std::string();
  const std::vector<char> all = gather_all(ex, std::vector<char>(bytes.begin(), bytes.end()));
  return encoder::deserialize_model(std::string_view(all.data(), all.size()), "rank 0's encoder");
}

// Every frame's code: each rank codes whole clips (its share of the frames), all gathered in
// frame order; a clip's codes depend on its frames alone, so they are one process's bits.
Result<std::vector<float>> codes_over_ranks(
    const encoder::EncoderModel<float>& model, const PoseSet& set, RankExchange& ex,
    const std::function<void(std::int64_t, std::int64_t)>& coded) {
  const RowShards shards = row_shards(set.frame_count(), ex.ranks(), clip_starts(set));
  const std::int64_t lo = shards.begin(ex.rank()), hi = shards.end(ex.rank());
  std::vector<encoder::ClipSpan> spans;
  for (const encoder::ClipSpan& s : clip_spans(set.clips)) {
    if (s.first >= lo && s.first < hi) spans.push_back({s.first - lo, s.count});
  }
  Result<std::vector<float>> mine =
      hi > lo ? encoder::encode_frames(model, set.poses.data() + lo * kPoseFloats, hi - lo,
                                       kPoseFloats, spans, 2, coded)
              : Result<std::vector<float>>(std::vector<float>{});
  if (!all_ok(ex, mine.ok()))
    return Error{mine ? "another rank failed to code its frames" : mine.error().message};
  if (ex.ranks() == 1) return mine;
  return gather_all(ex, mine.value());
}

}  // namespace

Result<BuildReport> build_index(const std::vector<std::string>& inputs, const BuildOptions& a) {
  const Stopwatch clock;
  const auto fail = [](const std::string& m) -> Result<BuildReport> { return Error{m}; };
  if (a.preset != "quick" && a.preset != "default")
    return fail("--preset must be quick or default");
  if (Status s = encoder::validate_rig_augmentation(a.augmentation); !s)
    return fail(s.error().message);
  if (a.augmentation.enabled() && !a.model.empty())
    return fail("--augment-rest and --augment-length train the encoder; with --model it is given");
  const std::string dir = a.cache.empty() ? a.out + ".cache" : a.cache;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(dir + ": cannot create the cache folder: " + ec.message());
  BuildReport built;
  std::map<std::string, std::string>& cache_log = built.cache;

  ImportOptions io;
  io.target_fps = a.fps;
  io.skip_frames = a.skip_frames;
  io.skip_bad = a.skip_bad;
  io.normalization = a.normalization;
  io.rest = a.rest;
  Result<ImportReport> report = timed("import", a, built, [&]() -> Result<ImportReport> {
    if (a.poses.empty()) return import_motions(inputs, io);
    // An earlier import's arrays (posetree-build import, or poses made elsewhere).
    if (!inputs.empty()) return Error{"give motion files or --poses and --clips, not both"};
    Result<PoseSet> set = read_pose_set(a.poses, a.clips);
    if (!set) return set.error();
    ImportReport r;
    r.poses = std::move(set.value());
    return r;
  });
  if (!report) return fail(report.error().message);
  for (const SkippedFile& s : report.value().skipped)
    say(a, "skipped %s: %s\n", s.path.c_str(), s.reason.c_str());
  built.skipped = report.value().skipped;
  PoseSet& set = report.value().poses;
  if (set.frame_count() < 4) return fail("an index needs at least 4 frames");
  ClipTags tags;  // read now, so a bad file is refused before the long stages
  if (!a.clip_tags.empty()) {
    Result<ClipTags> read = read_clip_tags_csv(a.clip_tags, set.clips);
    if (!read) return fail(read.error().message);
    tags = std::move(read.value());
  }
  ClipMirrors mirrors;  // the mirrors join the library before every stage that reads it
  if (a.mirror) {
    if (Status s = add_mirrored_clips(set, tags, mirrors); !s) return fail(s.error().message);
    say(a, "--mirror: %zu clips with their mirrors, %lld frames\n", set.clips.size(),
        static_cast<long long>(set.frame_count()));
  }

  const Result<int> method = ap_method(set.frame_count(), a);
  if (!method) return fail(method.error().message);
  const int sparse_k = method.value();
  Result<ApResult> ap = timed("abstraction", a, built, [&] {
    return build_detail::abstraction_stage(set, a, sparse_k, dir, cache_log);
  });
  if (!ap) return fail(ap.error().message);
  IndexContents c;
  c.clips = set.clips;
  c.poses = set.poses;
  c.exemplars = ap.value().exemplars;
  if (c.exemplars.size() < 2) return fail("AP found fewer than 2 exemplars; lower --delta");
  // Known now, so refused now: not after the tree and encoder stages' work.
  const auto k = static_cast<std::int64_t>(c.exemplars.size());
  const bool levels = a.max_leaves > 0 && k > a.max_leaves;
  if (Status s = check_exemplar_count(k); !s && !levels) return fail(s.error().message);
  if (a.max_exemplars > 0 && k > a.max_exemplars) {
    return fail("AP found " + std::to_string(k) + " exemplars, more than the " +
                std::to_string(a.max_exemplars) + " allowed; a larger --delta gives fewer");
  }
  for (std::int64_t label : ap.value().labels) {
    c.frame_cluster.push_back(static_cast<std::int32_t>(
        std::lower_bound(c.exemplars.begin(), c.exemplars.end(), label) - c.exemplars.begin()));
  }
  // The tree (or levels) and the encoder's training on rank 0; the other ranks wait for it.
  RankExchange& ex = ranks_of(a);
  const bool lead = ex.rank() == 0;
  std::string failure;
  Result<encoder::EncoderModel<float>> model = Error{"trained on rank 0"};
  if (lead) {
    if (Status s = tree_stages(c, levels, k, a, dir, built); !s) failure = s.error().message;
    if (failure.empty()) {
      model = timed("encoder", a, built,
                    [&] { return build_detail::encoder_stage(set, a, dir, cache_log); });
      if (model && model.value().config.code_dim != kCodeDimension)
        model = Error{"the encoder's codes are not 128-d"};
      if (!model) failure = model.error().message;
    }
  }
  if (!all_ok(ex, failure.empty()))
    return fail(lead ? failure : "rank 0 failed in the tree or encoder stage");
  if (ex.ranks() > 1) model = shared_model(ex, lead ? &model.value() : nullptr);
  if (!model) return fail(model.error().message);
  Result<std::vector<float>> codes = timed("codes", a, built, [&] {
    TreeProgressPrinter printer([&a](const std::string& line) { say(a, "%s", line.c_str()); });
    std::function<void(std::int64_t, std::int64_t)> coded;
    if (a.progress)
      coded = [&](std::int64_t done, std::int64_t total) {
        printer({"codes: frames", done, total});
      };
    return codes_over_ranks(model.value(), set, ex, coded);
  });
  if (!codes) return fail(codes.error().message);
  if (!lead) {  // rank 0 writes the file
    built.wrote = false;
    built.frames = set.frame_count();
    built.shards = ap.value().shards;
    built.peak_mib = std::max(built.peak_mib, peak_rss_mib());
    built.total_seconds = clock.seconds();
    return built;
  }
  c.codes = std::move(codes.value());
  c.encoder = encoder::serialize_model(model.value());
  c.clip_tags = std::move(tags);
  c.clip_mirrors = std::move(mirrors);
  if (set.frame_count() >= a.code_lists.min_frames) {
    CodeListOptions lo = a.code_lists;
    lo.seed = a.seed;
    c.code_lists = timed("knn-lists", a, built, [&] {
      return build_code_lists(c.codes.data(), set.frame_count(), set.clips, lo);
    });
    c.quantized_codes = timed("knn-quantized", a, built, [&] {
      return quantize_codes(c.codes.data(), set.frame_count(), c.code_lists);
    });
  }
  nlohmann::json parameters = {{"delta", a.delta},
                               {"normalization", normalization_key(a)},
                               {"ap", ap_method_name(sparse_k)},
                               {"K", a.neighbours},
                               {"ratio", a.ratio},
                               {"decay", a.decay},
                               {"max_quartets", a.max_quartets},
                               {"preset", a.preset},
                               {"max_leaves", a.max_leaves},
                               {"seed", a.seed}};
  if (a.augmentation.enabled()) {  // absent when off: earlier ids stay (refused with --model)
    parameters["augment_rest"] = a.augmentation.rest_degrees;
    parameters["augment_length"] = a.augmentation.bone_length;
  }
  c.metadata_json = nlohmann::json{
      {"tool", "posetree-build"},
      {"tool_version", posetree_version()},
      {"build_id", build_detail::build_identity(c, parameters.dump())},
      {"fps", a.fps},
      {"skeleton", "posetree 16-joint model, standard bone lengths (README)"},
      {"frames", set.frame_count()},
      {"clips", set.clips.size()},
      {"exemplars", c.exemplars.size()},
      {"mirrored", a.mirror},
      {"levels", level_sizes(c)},
      {"parameters",
       parameters}}.dump();
  const Status written = timed("write", a, built, [&]() -> Status {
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
  built.out = a.out;
  built.frames = set.frame_count();
  built.clips = set.clips.size();
  built.exemplars = c.exemplars.size();
  built.levels = level_sizes(c);
  built.ap = ap_method_name(sparse_k);
  built.shards = ap.value().shards;
  built.total_seconds = clock.seconds();
  built.peak_mib = std::max(built.peak_mib, peak_rss_mib());
  return built;
}

}  // namespace posetree
