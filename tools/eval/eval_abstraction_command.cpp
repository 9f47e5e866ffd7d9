#include "eval_abstraction_command.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/core/process_stats.h"
#include "posetree/eval/davies_bouldin.h"
#include "posetree/eval/kmeans.h"
#include "posetree/eval/splitting.h"
#include "posetree/import/motion_importer.h"

namespace posetree {
namespace {

struct SeedFigures {
  const char* name;
  std::vector<std::string> trials;
  std::int64_t n, k;
  double dbi_ap, dbi_kmeans;
};

std::vector<std::string> trials(const char* subject, int first, int last) {
  std::vector<std::string> out;
  char name[16];
  for (int i = first; i <= last; ++i) {
    std::snprintf(name, sizeof name, "%s_%02d", subject, i);
    out.push_back(name);
  }
  return out;
}

// The seed's three sets (§4.1) and its reported figures.
std::vector<SeedFigures> seed_sets() {
  std::vector<std::string> third = trials("01", 1, 14);
  for (const std::string& t : trials("02", 1, 6)) third.push_back(t);
  return {{"01_01-01_05", trials("01", 1, 5), 5068, 970, 0.753, 1.487},
          {"01_01-01_10", trials("01", 1, 10), 10088, 2115, 0.764, 1.350},
          {"01_01-01_14 + 02_01-02_06", third, 15051, 3515, 0.750, 1.292}};
}

struct EvalArgs {
  std::string cmu = "../shared/data/cmu";
  std::vector<int> sets = {1, 2, 3};
  double delta = 0.2;
  unsigned long long seed = 0;
  bool json = false;
};

Result<nlohmann::json> evaluate(const SeedFigures& set, const EvalArgs& a) {
  const Stopwatch clock;
  std::vector<std::string> files;
  for (const std::string& t : set.trials)
    files.push_back(a.cmu + "/asf-amc/" + t.substr(0, 2) + "/" + t + ".amc");
  Result<ImportReport> report = import_motions(files, ImportOptions{});
  if (!report) return report.error();
  const std::vector<float>& poses = report.value().poses.poses;
  const std::int64_t n = report.value().poses.frame_count();
  ApOptions options;
  options.delta = a.delta;
  std::fprintf(stderr, "set %s: AP over %lld poses\n", set.name, static_cast<long long>(n));
  Result<ApResult> ap = abstract_poses(poses.data(), n, options, set.name);
  if (!ap) return ap.error();
  const auto k = static_cast<std::int64_t>(ap.value().exemplars.size());
  Result<double> dbi_ap = davies_bouldin(poses.data(), n, kPoseFloats, ap.value().labels);
  if (!dbi_ap) return dbi_ap.error();
  std::fprintf(stderr, "set %s: k = %lld; KMeans and Splitting at that k\n", set.name,
               static_cast<long long>(k));
  Result<KMeansResult> km = kmeans(poses.data(), n, kPoseFloats, k, a.seed);
  if (!km) return km.error();
  Result<double> dbi_km = davies_bouldin(poses.data(), n, kPoseFloats, km.value().labels);
  if (!dbi_km) return dbi_km.error();
  Result<SplittingResult> split = split_to_k(poses.data(), n, k);
  if (!split) return split.error();
  Result<double> dbi_split = davies_bouldin(poses.data(), n, kPoseFloats, split.value().labels);
  if (!dbi_split) return dbi_split.error();
  return nlohmann::json{
      {"set", set.name},
      {"n", n},
      {"k", k},
      {"ap_iterations", ap.value().iterations},
      {"ap_converged", ap.value().converged},
      {"splitting_k", split.value().k},
      {"dbi",
       {{"ap", dbi_ap.value()}, {"kmeans", dbi_km.value()}, {"splitting", dbi_split.value()}}},
      {"seed",
       {{"n", set.n}, {"k", set.k}, {"dbi_ap", set.dbi_ap}, {"dbi_kmeans", set.dbi_kmeans}}},
      {"seconds", clock.seconds()}};
}

int run(const EvalArgs& a) {
  const std::vector<SeedFigures> sets = seed_sets();
  nlohmann::json all = nlohmann::json::array();
  if (!a.json) {
    std::printf("%-27s %6s %5s %7s %7s %7s | seed: %6s %5s %7s %7s\n", "set", "n", "k", "DBI AP",
                "KMeans", "Split", "n", "k", "DBI AP", "KMeans");
  }
  for (int s : a.sets) {
    if (s < 1 || s > 3) return std::fprintf(stderr, "error: --sets takes 1, 2, 3\n"), 1;
    Result<nlohmann::json> r = evaluate(sets[s - 1], a);
    if (!r) return std::fprintf(stderr, "error: %s\n", r.error().message.c_str()), 1;
    const nlohmann::json& j = r.value();
    if (!a.json) {
      std::printf("%-27s %6lld %5lld %7.3f %7.3f %7.3f | %12lld %5lld %7.3f %7.3f\n",
                  sets[s - 1].name, j["n"].get<long long>(), j["k"].get<long long>(),
                  j["dbi"]["ap"].get<double>(), j["dbi"]["kmeans"].get<double>(),
                  j["dbi"]["splitting"].get<double>(), static_cast<long long>(sets[s - 1].n),
                  static_cast<long long>(sets[s - 1].k), sets[s - 1].dbi_ap,
                  sets[s - 1].dbi_kmeans);
      std::fflush(stdout);
    }
    all.push_back(j);
  }
  if (a.json)
    std::cout << nlohmann::json{{"sets", all}, {"peak_rss_mib", peak_rss_mib()}}.dump(2) << "\n";
  return 0;
}

}  // namespace

void add_eval_abstraction_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand(
      "abstraction", "DBI of AP, KMeans and Splitting on the seed's three CMU sets");
  cmd->add_option("--cmu", args->cmu, "Folder holding asf-amc/01 and asf-amc/02")
      ->capture_default_str();
  cmd->add_option("--sets", args->sets, "Which sets (1, 2, 3)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--delta", args->delta, "AP preference factor")->capture_default_str();
  cmd->add_option("--seed", args->seed, "KMeans seed")->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the results as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run(*args); });
}

}  // namespace posetree
