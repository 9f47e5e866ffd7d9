// Benchmark: quartet counts and times against R and against the number of exemplars, and wQMC
// time (the seed's Figure 21), on exemplars sampled evenly from a poses.npy.
#include <cstdio>
#include <string>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/tree/quartet_maxcut.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: bench-tree poses.npy [max-quartets] (e.g. from all of ../shared/data)\n");
    return 2;
  }
  posetree::Result<std::vector<float>> poses = posetree::read_poses_npy(argv[1]);
  if (!poses) return std::fprintf(stderr, "error: %s\n", poses.error().message.c_str()), 1;
  const long long cap = argc > 2 ? std::stoll(argv[2]) : 4'000'000;
  const auto frames = static_cast<long long>(poses.value().size() / posetree::kPoseFloats);
  std::printf("%6s %5s %14s %14s %10s %9s %9s %8s %9s\n", "n", "R", "pairs", "reliable", "kept",
              "quart_s", "wqmc_s", "share", "rss_MiB");
  for (int n : {100, 300, 1000, 3000}) {
    if (n > frames) break;
    std::vector<const float*> ex;
    for (int i = 0; i < n; ++i)
      ex.push_back(&poses.value()[(i * frames / n) * posetree::kPoseFloats]);
    for (double ratio : {1.1, 1.2, 1.5, 2.0}) {
      if (n >= 1000 && ratio != 1.2) continue;  // the R sweep on the small sets keeps this short
      posetree::QuartetOptions options;
      options.ratio = ratio;
      options.max_per_type = cap / posetree::kFeatureTypeCount;
      std::vector<posetree::QuartetStats> stats;
      const posetree::Stopwatch qclock;
      std::vector<posetree::Quartet> q = posetree::pose_quartets(ex, options, &stats);
      const double qs = qclock.seconds();
      long long pairs = 0, reliable = 0;
      for (const auto& s : stats) pairs += s.candidate_pairs, reliable += s.reliable;
      const std::vector<posetree::Quartet> kept = q;
      const posetree::Stopwatch tclock;
      const posetree::UnrootedTree tree = posetree::quartet_maxcut_tree(n, std::move(q), {});
      const double ts = tclock.seconds();
      std::printf("%6d %5.2f %14lld %14lld %10zu %9.2f %9.2f %8.4f %9.1f\n", n, ratio, pairs,
                  reliable, kept.size(), qs, ts, posetree::satisfied_share(tree, kept),
                  posetree::peak_rss_mib());
      std::fflush(stdout);
    }
  }
  return 0;
}
