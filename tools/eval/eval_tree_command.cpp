#include "eval_tree_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <random>

#include <nlohmann/json.hpp>

#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/eval/hierarchical_kmeans.h"
#include "posetree/eval/neighbor_joining.h"
#include "posetree/eval/neighborhood_eval.h"
#include "posetree/tree/quartet_maxcut.h"

namespace posetree {
namespace {

struct EvalTreeArgs {
  std::string poses, clips, exemplars;
  std::vector<int> sizes = {100, 300};
  unsigned long long seed = 1;
  int s_max = 10;
  long long max_quartets = 4'000'000;
  bool json = false;
};

// Per-frame joint velocities (m/s) within each clip: central differences, one-sided at the ends.
std::vector<float> joint_velocities(const PoseSet& set) {
  std::vector<float> v(set.poses.size(), 0.0f);
  for (const ClipRecord& c : set.clips) {
    for (std::int64_t f = c.first_frame; f < c.first_frame + c.frame_count; ++f) {
      const std::int64_t prev = std::max(c.first_frame, f - 1);
      const std::int64_t next = std::min(c.first_frame + c.frame_count - 1, f + 1);
      if (next == prev) continue;
      const double scale = c.fps / static_cast<double>(next - prev);
      for (int k = 0; k < kPoseFloats; ++k) {
        v[f * kPoseFloats + k] = static_cast<float>(
            (set.poses[next * kPoseFloats + k] - set.poses[prev * kPoseFloats + k]) * scale);
      }
    }
  }
  return v;
}

// The largest joint displacement between two poses (the abstraction stage's measure).
std::vector<double> max_joint_distances(const std::vector<float>& x) {
  const int n = static_cast<int>(x.size() / kPoseFloats);
  std::vector<double> d(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      double worst = 0;
      for (int v = 0; v < kJointCount; ++v) {
        double s = 0;
        for (int k = 0; k < 3; ++k) {
          const double e = x[i * kPoseFloats + 3 * v + k] - x[j * kPoseFloats + 3 * v + k];
          s += e * e;
        }
        worst = std::max(worst, std::sqrt(s));
      }
      d[static_cast<std::size_t>(i) * n + j] = worst;
    }
  }
  return d;
}

std::vector<float> rows(const std::vector<float>& data, const std::vector<std::int64_t>& frames) {
  std::vector<float> out;
  for (std::int64_t f : frames)
    out.insert(out.end(), &data[f * kPoseFloats], &data[(f + 1) * kPoseFloats]);
  return out;
}

nlohmann::json evaluate_size(const PoseSet& set, const std::vector<float>& velocity,
                             const std::vector<std::int64_t>& sample, const EvalTreeArgs& a) {
  const int n = static_cast<int>(sample.size());
  const std::vector<float> poses = rows(set.poses, sample);
  std::vector<const float*> ex;
  for (int i = 0; i < n; ++i) ex.push_back(&poses[static_cast<std::size_t>(i) * kPoseFloats]);
  std::map<std::string, std::vector<int>> refs = {
      {"velocity", rank_distances(euclidean_distances(rows(velocity, sample), kPoseFloats), n)},
      {"max_joint", rank_distances(max_joint_distances(poses), n)}};

  QuartetOptions qo;
  qo.max_per_type = a.max_quartets / kFeatureTypeCount;
  qo.seed = a.seed;
  const std::vector<Quartet> weighted = pose_quartets(ex, qo, nullptr);
  qo.weighted = false;
  const std::vector<Quartet> plain = pose_quartets(ex, qo, nullptr);
  MaxCutOptions mo;
  mo.seed = a.seed;
  std::map<std::string, UnrootedTree> trees = {
      {"wqmc", quartet_maxcut_tree(n, weighted, mo)},
      {"qmc", quartet_maxcut_tree(n, plain, mo)},
      {"nj", neighbor_joining_tree(euclidean_distances(poses, kPoseFloats), n)},
      {"kmeans", hierarchical_kmeans_tree(poses, kPoseFloats, a.seed)}};
  std::map<std::string, std::vector<int>> spaces;
  nlohmann::json share;
  for (const auto& [name, tree] : trees) {
    spaces[name] = rank_distances(tree_distances(tree), n);
    share[name] = satisfied_share(tree, weighted);
  }
  spaces["pca"] = rank_distances(euclidean_distances(pca_2d(poses, kPoseFloats), 2), n);

  nlohmann::json out = {{"n", n}, {"quartets", weighted.size()}, {"satisfied_weight_share", share}};
  for (const auto& [ref, rank_g] : refs) {
    for (const auto& [name, rank_a] : spaces) {
      std::vector<double> by_s;
      for (int s = 1; s <= a.s_max; ++s) by_s.push_back(average_deviation(rank_g, rank_a, n, s));
      out["D"][ref][name] = by_s;
    }
  }
  for (const auto& [x, rank_x] : spaces) {
    for (const auto& [y, rank_y] : spaces)
      out["D_between_at_s5"][x][y] = average_deviation(rank_x, rank_y, n, 5);
  }
  return out;
}

void print_table(const nlohmann::json& r, int s_max) {
  std::printf("\nn = %d exemplars, %zu weighted quartets\n", r["n"].get<int>(),
              r["quartets"].get<std::size_t>());
  for (const auto& [ref, methods] : r["D"].items()) {
    std::printf("D against %s distance (s = 1..%d)\n", ref.c_str(), s_max);
    for (const auto& [name, values] : methods.items()) {
      std::printf("  %-7s", name.c_str());
      for (double v : values) std::printf(" %7.2f", v);
      std::printf("\n");
    }
  }
  std::printf("weighted share of the wQMC quartets each tree satisfies:");
  for (const auto& [name, v] : r["satisfied_weight_share"].items())
    std::printf(" %s %.3f", name.c_str(), v.get<double>());
  std::printf("\nD between methods at s = 5:\n         ");
  for (const auto& [name, _] : r["D_between_at_s5"].items()) std::printf(" %7s", name.c_str());
  std::printf("\n");
  for (const auto& [x, row] : r["D_between_at_s5"].items()) {
    std::printf("  %-7s", x.c_str());
    for (const auto& [y, v] : row.items()) std::printf(" %7.2f", v.get<double>());
    std::printf("\n");
  }
}

int run(const EvalTreeArgs& a) {
  const Stopwatch clock;
  Result<PoseSet> set = read_pose_set(a.poses, a.clips);
  if (!set) return std::fprintf(stderr, "error: %s\n", set.error().message.c_str()), 1;
  Result<std::vector<std::int64_t>> ex = read_exemplars_npy(a.exemplars, set.value().frame_count());
  if (!ex) return std::fprintf(stderr, "error: %s\n", ex.error().message.c_str()), 1;
  if (a.s_max < 1 || a.s_max > 100)
    return std::fprintf(stderr, "error: --s-max must be 1..100\n"), 1;
  const std::vector<float> velocity = joint_velocities(set.value());
  nlohmann::json all = {
      {"exemplars", ex.value().size()}, {"seed", a.seed}, {"results", nlohmann::json::array()}};
  for (int size : a.sizes) {
    if (size < 4 || size > static_cast<int>(ex.value().size())) {
      std::fprintf(stderr, "error: --sizes %d: must be 4..%zu (the exemplars given)\n", size,
                   ex.value().size());
      return 1;
    }
    std::vector<std::int64_t> sample = ex.value();
    std::mt19937_64 rng(a.seed);
    std::shuffle(sample.begin(), sample.end(), rng);
    sample.resize(static_cast<std::size_t>(size));
    std::sort(sample.begin(), sample.end());
    nlohmann::json r = evaluate_size(set.value(), velocity, sample, a);
    if (!a.json) print_table(r, a.s_max);
    all["results"].push_back(r);
  }
  all["seconds"] = clock.seconds();
  all["peak_rss_mib"] = peak_rss_mib();
  if (a.json) std::cout << all.dump(2) << "\n";
  return 0;
}

}  // namespace

void add_eval_tree_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EvalTreeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tree", "D (Formula 7) and quartet satisfaction of WQMC, QMC, NJ, KMeans, PCA");
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--clips", args->clips, "Clip table (CSV) for the velocity reference")
      ->required();
  cmd->add_option("--exemplars", args->exemplars, "AP exemplars to sample from (.npy)")->required();
  cmd->add_option("--sizes", args->sizes, "Sample sizes")->delimiter(',')->capture_default_str();
  cmd->add_option("--seed", args->seed, "Sampling and method seed")->capture_default_str();
  cmd->add_option("--s-max", args->s_max, "Largest neighbourhood size s")->capture_default_str();
  cmd->add_option("--max-quartets", args->max_quartets, "Quartet cap per method")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the results as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run(*args); });
}

}  // namespace posetree
