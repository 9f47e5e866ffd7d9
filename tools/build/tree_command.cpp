#include "tree_command.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "posetree/core/atomic_file.h"
#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/eval/hierarchical_kmeans.h"
#include "posetree/eval/neighbor_joining.h"
#include "posetree/eval/neighborhood_eval.h"
#include "posetree/tree/quartet_maxcut.h"
#include "posetree/tree/tree_progress.h"

namespace posetree {
namespace {

struct TreeArgs {
  std::string poses;
  std::string exemplars;
  std::string method = "wqmc";
  std::string newick;
  std::string quartets;
  int neighbours = 30;
  double ratio = 1.2;
  double decay = 0.95;
  long long max_quartets = 4'000'000;
  unsigned long long seed = 1;
  bool json = false;
};

Status check_args(const TreeArgs& a) {
  if (a.method != "wqmc" && a.method != "qmc" && a.method != "nj" && a.method != "kmeans") {
    return Error{"--method: '" + a.method + "' is not one of wqmc, qmc, nj, kmeans"};
  }
  if (a.neighbours < 1 || a.neighbours > 1000) return Error{"--K must be between 1 and 1000"};
  if (!(a.ratio >= 1.0 && a.ratio < 100)) return Error{"--ratio must be at least 1"};
  if (!(a.decay > 0 && a.decay <= 1)) return Error{"--decay must be in (0, 1]"};
  if (a.max_quartets < 4) return Error{"--max-quartets must be at least 4"};
  if (!a.quartets.empty() && a.method != "wqmc" && a.method != "qmc") {
    return Error{"--quartets needs --method wqmc or qmc"};
  }
  return Ok{};
}

int run_tree(const TreeArgs& a) {
  const Stopwatch clock;
  const auto fail = [](const std::string& message) {
    std::fprintf(stderr, "error: %s\n", message.c_str());
    return 1;
  };
  if (Status s = check_args(a); !s) return fail(s.error().message);
  Result<std::vector<float>> poses = read_poses_npy(a.poses);
  if (!poses) return fail(poses.error().message);
  const auto frames = static_cast<std::int64_t>(poses.value().size() / kPoseFloats);
  Result<std::vector<std::int64_t>> exemplars = read_exemplars_npy(a.exemplars, frames);
  if (!exemplars) return fail(exemplars.error().message);
  const std::vector<std::int64_t>& labels = exemplars.value();
  const int n = static_cast<int>(labels.size());
  if (n < 2) return fail(a.exemplars + ": a tree needs at least 2 exemplars");
  std::vector<const float*> ex;
  for (std::int64_t f : labels)
    ex.push_back(&poses.value()[static_cast<std::size_t>(f) * kPoseFloats]);

  nlohmann::json summary = {{"n", n}, {"method", a.method}};
  UnrootedTree tree;
  std::vector<float> points;
  for (const float* p : ex) points.insert(points.end(), p, p + kPoseFloats);
  if (a.method == "nj") {
    tree = neighbor_joining_tree(euclidean_distances(points, kPoseFloats), n);
  } else if (a.method == "kmeans") {
    tree = hierarchical_kmeans_tree(points, kPoseFloats, a.seed);
  } else {
    QuartetOptions options;
    options.neighbours = a.neighbours;
    options.ratio = a.ratio;
    options.decay = a.decay;
    options.weighted = a.method == "wqmc";
    options.max_per_type = a.max_quartets / kFeatureTypeCount;
    options.seed = a.seed;
    TreeProgressPrinter printer([](const std::string& line) { std::fputs(line.c_str(), stderr); });
    options.progress = printer.callback();
    std::vector<QuartetStats> stats;
    const Stopwatch quartet_clock;
    std::vector<Quartet> quartets = pose_quartets(ex, options, &stats);
    summary["quartet_seconds"] = quartet_clock.seconds();
    nlohmann::json per_type;
    for (int t = 0; t < kFeatureTypeCount; ++t) {
      per_type[std::string(kFeatureTypeNames[t])] = {{"candidate_pairs", stats[t].candidate_pairs},
                                                     {"reliable", stats[t].reliable},
                                                     {"kept", stats[t].kept}};
    }
    summary["quartets"] = per_type;
    summary["quartet_count"] = quartets.size();
    std::fprintf(stderr, "quartets: %zu in %.2f s\n", quartets.size(), quartet_clock.seconds());
    if (!a.quartets.empty()) {
      if (Status s = write_file_atomically(a.quartets, format_quartets(quartets, labels)); !s) {
        return fail(s.error().message);
      }
    }
    MaxCutOptions cut;
    cut.seed = a.seed;
    cut.progress = printer.callback();
    const Stopwatch cut_clock;
    const std::vector<Quartet> kept = quartets;
    tree = quartet_maxcut_tree(n, std::move(quartets), cut);
    summary["maxcut_seconds"] = cut_clock.seconds();
    summary["satisfied_weight_share"] = satisfied_share(tree, kept);
  }
  if (Status s = validate_tree(tree); !s) return fail("internal: " + s.error().message);
  if (!a.newick.empty()) {
    if (Status s = write_file_atomically(a.newick, to_newick(tree, labels) + "\n"); !s) {
      return fail(s.error().message);
    }
  }
  summary["seconds"] = clock.seconds();
  summary["peak_rss_mib"] = peak_rss_mib();
  if (a.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::printf("tree over %d exemplars (%s) in %.2f s", n, a.method.c_str(), clock.seconds());
    if (summary.contains("satisfied_weight_share")) {
      std::printf(", %zu quartets, %.1f %% of their weight satisfied",
                  summary["quartet_count"].get<std::size_t>(),
                  100 * summary["satisfied_weight_share"].get<double>());
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

void add_tree_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TreeArgs>();
  CLI::App* cmd = app.add_subcommand("tree", "Arrange exemplar poses in an unrooted tree (wQMC)");
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--exemplars", args->exemplars, "Exemplar frame indices (sorted int64 .npy)")
      ->required();
  cmd->add_option("--method", args->method, "wqmc, qmc (all weights 1), nj or kmeans")
      ->capture_default_str();
  cmd->add_option("--K", args->neighbours, "Neighbours per exemplar for quartets")
      ->capture_default_str();
  cmd->add_option("--ratio", args->ratio, "R: bridge / inner distance for a reliable quartet")
      ->capture_default_str();
  cmd->add_option("--decay", args->decay, "lambda: weight decay with neighbour rank")
      ->capture_default_str();
  cmd->add_option("--max-quartets", args->max_quartets, "Cap on quartets (seeded uniform sample)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Seed for sampling and the max-cut heuristic")
      ->capture_default_str();
  cmd->add_option("--newick", args->newick, "Write the tree here (leaves: exemplar frame indices)");
  cmd->add_option("--quartets", args->quartets, "Write the quartets here, one a,b|c,d:w per line");
  cmd->add_flag("--json", args->json, "Print the summary as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run_tree(*args); });
}

}  // namespace posetree
