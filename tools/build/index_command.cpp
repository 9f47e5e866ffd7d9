#include "index_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "builder_ranks.h"
#include "normalization_options.h"
#include "posetree/build/build_index.h"
#include "rig_noise_options.h"
#include "shards_summary.h"

namespace posetree {
namespace {

struct IndexArgs {
  std::vector<std::string> inputs;
  BuildOptions options;
  bool json = false;
};

nlohmann::json summary_json(const BuildReport& r) {
  nlohmann::json seconds, peak_mib;
  for (const auto& [stage, t] : r.stages) {
    seconds[stage] = t.seconds;
    peak_mib[stage] = t.peak_mib;
  }
  return {{"out", r.out},
          {"frames", r.frames},
          {"clips", r.clips},
          {"exemplars", r.exemplars},
          {"levels", r.levels},
          {"ap", r.ap},
          {"seconds", seconds},
          {"peak_rss_mib_per_stage", peak_mib},
          {"peak_rss_per_stage", r.per_stage_peaks ? "stage" : "process so far"},
          {"cache", r.cache},
          {"total_seconds", r.total_seconds},
          {"peak_rss_mib", r.peak_mib}};
}

int run(IndexArgs& a) {
  const bool lead = is_lead_rank();
  if (lead) a.options.progress = [](const std::string& line) { std::fputs(line.c_str(), stderr); };
  a.options.exchange = &builder_ranks();
  Result<BuildReport> built = build_index(a.inputs, a.options);
  if (!built) {
    if (builder_ranks().ranks() > 1)
      std::fprintf(stderr, "error (rank %d): %s\n", builder_ranks().rank(),
                   built.error().message.c_str());
    else
      std::fprintf(stderr, "error: %s\n", built.error().message.c_str());
    return 1;
  }
  const BuildReport& r = built.value();
  const nlohmann::json shards = shards_json(r.shards, r.total_seconds);
  if (!lead) return 0;
  if (a.json) {
    nlohmann::json j = summary_json(r);
    if (r.ap.rfind("sparse", 0) == 0) j.update(shards);
    std::cout << j.dump(2) << "\n";
  } else {
    std::string levels;
    for (std::size_t k = 1; k < r.levels.size(); ++k)
      levels += (k == 1 ? " (levels above:" : "") + std::string(" ") + std::to_string(r.levels[k]) +
                (k + 1 == r.levels.size() ? ")" : "");
    std::printf("wrote %s: %lld frames, %zu clips, %zu exemplars%s in %.1f s\n", r.out.c_str(),
                static_cast<long long>(r.frames), r.clips, r.exemplars, levels.c_str(),
                r.total_seconds);
  }
  return 0;
}

}  // namespace

void add_index_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<IndexArgs>();
  BuildOptions* a = &args->options;
  CLI::App* cmd = app.add_subcommand("index", "Run the whole pipeline into one index file");
  CLI::Option* inputs = cmd->add_option(
      "inputs", args->inputs, "Motion files (.bvh, .amc, .fbx, .glb, .gltf, .dae) or folders");
  CLI::Option* poses = cmd->add_option(
      "--poses", a->poses, "Instead of motion files: an import's poses.npy (N x 16 x 3)");
  CLI::Option* clips = cmd->add_option("--clips", a->clips, "With --poses: its clips.csv");
  poses->needs(clips)->excludes(inputs);
  clips->needs(poses);
  cmd->add_option("--out", a->out, "The index file to write (atomically)")->required();
  cmd->add_option("--preset", a->preset, "quick (sample, tests) or default")->capture_default_str();
  cmd->add_option("--model", a->model, "Use this trained encoder instead of training one");
  cmd->add_option("--clip-tags", a->clip_tags,
                  "CSV of clip name, then its tags (action, performer, day, select/NG)");
  cmd->add_flag("--mirror", a->mirror,
                "Add each clip's left/right mirror to the library (as CLIP~mirror)");
  cmd->add_option("--cache", a->cache, "Stage cache folder (default: OUT.cache)");
  cmd->add_option("--fps", a->fps, "Target frame rate")->capture_default_str();
  cmd->add_option("--skip-frames", a->skip_frames, "Drop this many leading frames of each clip");
  cmd->add_flag("--skip-bad", a->skip_bad, "Index the other files when one is bad");
  add_normalization_options(cmd, a->normalization, a->rest);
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
  cmd->add_option("--budget-segments", a->budget_segments,
                  "Encoder segment-steps drawn across the library instead of epochs (default: "
                  "epochs, capped at 4096 quick / 32768 default)")
      ->check(CLI::Range(1LL, 1LL << 40));
  add_rig_noise_options(cmd, a->augmentation);
  cmd->add_option("--hidden", a->hidden, "Encoder LSTM units (default: the preset's)");
  cmd->add_option("--max-leaves", a->max_leaves,
                  "Most leaves of the top tree: more exemplars get levels above them (0: one "
                  "level, at most 65536 exemplars)")
      ->check(CLI::Range(0LL, 65536LL))
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of every stage")->capture_default_str();
  cmd->add_option("--knn-lists-min-frames", a->code_lists.min_frames,
                  "Store KNN's inverted file from this many frames up (below: the exact scan)")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  cmd->callback([args, &exit_code]() {
    if (args->inputs.empty() && args->options.poses.empty()) {
      std::fprintf(stderr, "error: give motion files or folders, or --poses and --clips\n");
      exit_code = 2;
      return;
    }
    exit_code = run(*args);
  });
}

}  // namespace posetree
