// Benchmark: import throughput (source frames per second) and peak memory over the given inputs.
#include <cstdio>
#include <string>
#include <vector>

#include "posetree/core/process_stats.h"
#include "posetree/import/motion_importer.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench-import FILE_OR_FOLDER... (e.g. ../shared/data)\n");
    return 2;
  }
  const std::vector<std::string> inputs(argv + 1, argv + argc);
  const int kRuns = 3;
  double best = 1e300;
  posetree::ImportReport last;
  for (int run = 0; run < kRuns; ++run) {
    const posetree::Stopwatch clock;
    posetree::Result<posetree::ImportReport> report =
        posetree::import_motions(inputs, posetree::ImportOptions{});
    const double seconds = clock.seconds();
    if (!report) {
      std::fprintf(stderr, "error: %s\n", report.error().message.c_str());
      return 1;
    }
    best = std::min(best, seconds);
    last = std::move(report.value());
  }
  std::printf("clips %zu  source frames %lld  output frames %lld (30 fps)\n",
              last.poses.clips.size(), static_cast<long long>(last.source_frames),
              static_cast<long long>(last.poses.frame_count()));
  std::printf("best of %d: %.3f s  = %.0f source frames/s, %.0f output frames/s\n", kRuns, best,
              last.source_frames / best, last.poses.frame_count() / best);
  std::printf("peak RSS %.1f MiB\n", posetree::peak_rss_mib());
  return 0;
}
