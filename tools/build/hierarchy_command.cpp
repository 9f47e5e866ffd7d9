#include "hierarchy_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/hierarchy/exemplar_hierarchy.h"
#include "posetree/hierarchy/hierarchy_files.h"
#include "posetree/tree/tree_progress.h"

namespace posetree {
namespace {

struct HierarchyArgs {
  std::string poses;
  std::string exemplars;
  std::string out;
  long long max_leaves = kDefaultMaxLeaves;
  double delta = 0.2;
  int neighbours = 30;
  double ratio = 1.2;
  double decay = 0.95;
  long long max_quartets = 4'000'000;
  unsigned long long seed = 1;
  int sparse = 0;
  int threads = 2;
  bool json = false;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

HierarchyOptions options_from(const HierarchyArgs& a) {
  HierarchyOptions o;
  o.max_leaves = a.max_leaves;
  o.delta = a.delta;
  o.sparse = a.sparse;
  o.threads = a.threads;
  o.quartets.neighbours = a.neighbours;
  o.quartets.ratio = a.ratio;
  o.quartets.decay = a.decay;
  o.quartets.max_per_type = a.max_quartets / kFeatureTypeCount;
  o.quartets.seed = a.seed;
  o.quartets.threads = a.threads;
  o.maxcut.seed = a.seed;
  return o;
}

nlohmann::json summary(const Hierarchy& h, double seconds) {
  nlohmann::json levels = nlohmann::json::array();
  for (const HierarchyLevel& l : h.levels) {
    std::size_t largest = 0;
    for (const HierarchyGroup& g : l.groups) largest = std::max(largest, g.members.size());
    nlohmann::json j = {{"exemplars", l.exemplars.size()}};
    if (!l.groups.empty()) {
      j.update({{"groups", l.groups.size()},
                {"largest_group", largest},
                {"delta", l.delta},
                {"preference", l.preference},
                {"ap", l.sparse ? "sparse" : "dense"},
                {"iterations", l.iterations},
                {"converged", l.converged},
                {"attempts", l.attempts},
                {"seconds", l.seconds}});
    }
    levels.push_back(j);
  }
  return {{"levels", levels},
          {"top", h.levels.back().exemplars.size()},
          {"top_tree_seconds", h.top_tree_seconds},
          {"seconds", seconds},
          {"peak_rss_mib", peak_rss_mib()}};
}

int run_hierarchy(const HierarchyArgs& a) {
  const Stopwatch clock;
  if (a.neighbours < 1 || a.neighbours > 1000) return fail("--K must be between 1 and 1000");
  if (!(a.ratio >= 1.0 && a.ratio < 100)) return fail("--ratio must be at least 1");
  if (!(a.decay > 0 && a.decay <= 1)) return fail("--decay must be in (0, 1]");
  if (a.max_quartets < 4) return fail("--max-quartets must be at least 4");
  if (a.max_leaves < 2)
    return fail("--max-leaves must be at least 2, got " + std::to_string(a.max_leaves));
  if (!(a.delta > 0)) return fail("--delta must be positive");
  if (a.threads < 1) return fail("--threads must be at least 1");
  HierarchyOptions o = options_from(a);
  if (Status s = validate_hierarchy_options(o); !s) return fail(s.error().message);
  Result<std::vector<float>> poses = read_poses_npy(a.poses);
  if (!poses) return fail(poses.error().message);
  const auto frames = static_cast<std::int64_t>(poses.value().size() / kPoseFloats);
  Result<std::vector<std::int64_t>> exemplars = read_exemplars_npy(a.exemplars, frames);
  if (!exemplars) return fail(exemplars.error().message);
  if (exemplars.value().size() < 2)
    return fail(a.exemplars + ": a tree needs at least 2 exemplars");
  TreeProgressPrinter printer([](const std::string& line) { std::fputs(line.c_str(), stderr); });
  std::string step;
  o.progress = [&](const HierarchyProgress& p) {
    step = "level " + std::to_string(p.level) + ": " + std::string(p.step);
    printer(TreeProgress{step, p.done, p.total, p.share});
  };
  Result<Hierarchy> h = build_hierarchy(poses.value().data(), frames, exemplars.value(), o);
  if (!h) return fail(a.exemplars + ": " + h.error().message);
  if (Status s = write_hierarchy_files(h.value(), a.out); !s) return fail(s.error().message);
  const nlohmann::json j = summary(h.value(), clock.seconds());
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("hierarchy of %zu levels:", h.value().levels.size());
  for (const HierarchyLevel& l : h.value().levels) std::printf(" %zu", l.exemplars.size());
  std::printf(" exemplars, in %.2f s, %.0f MiB; written to %s\n", clock.seconds(), peak_rss_mib(),
              a.out.c_str());
  return 0;
}

}  // namespace

void add_hierarchy_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<HierarchyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "hierarchy", "Cluster the exemplars again until the top level fits; a tree per group");
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--exemplars", args->exemplars, "Exemplar frame indices (sorted int64 .npy)")
      ->required();
  cmd->add_option("--out", args->out, "Folder for each level's .npy arrays and Newick trees")
      ->required();
  cmd->add_option("--max-leaves", args->max_leaves, "Most exemplars of the top level")
      ->capture_default_str();
  cmd->add_option("--delta", args->delta, "Each level's first preference factor (x median)")
      ->capture_default_str();
  cmd->add_option("--K", args->neighbours, "Neighbours per exemplar for quartets")
      ->capture_default_str();
  cmd->add_option("--ratio", args->ratio, "R: bridge / inner distance for a reliable quartet")
      ->capture_default_str();
  cmd->add_option("--decay", args->decay, "lambda: weight decay with neighbour rank")
      ->capture_default_str();
  cmd->add_option("--max-quartets", args->max_quartets, "Cap on quartets per tree (seeded sample)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed for sampling and the max-cut heuristic")
      ->capture_default_str();
  cmd->add_option("--sparse", args->sparse, "Sparse AP over K neighbours on every level")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", args->threads, "Worker threads")->capture_default_str();
  cmd->add_flag("--json", args->json, "Print levels, sizes, time and peak memory as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run_hierarchy(*args); });
}

}  // namespace posetree
