// The tree stage's progress reports: complete, in order, and without effect on the results.
#include <catch2/catch.hpp>

#include <chrono>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "posetree/core/skeleton16.h"
#include "posetree/tree/quartet_maxcut.h"
#include "posetree/tree/tree_progress.h"

using namespace posetree;
using Catch::Matchers::Contains;

namespace {

// Seeded random poses (48 floats each) around a few centres.
std::vector<float> random_poses(int n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  std::vector<float> poses(static_cast<std::size_t>(n) * kPoseFloats);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < kPoseFloats; ++j)
      poses[static_cast<std::size_t>(i) * kPoseFloats + j] = 0.2f * ((i % 5) + j % 3) + noise(rng);
  }
  return poses;
}

struct Seen {
  std::int64_t calls = 0;
  std::int64_t last_done = 0, last_total = 0;
  bool monotone = true;
};

bool same(const std::vector<Quartet>& x, const std::vector<Quartet>& y) {
  if (x.size() != y.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (x[i].a != y[i].a || x[i].b != y[i].b || x[i].c != y[i].c || x[i].d != y[i].d ||
        x[i].w != y[i].w)
      return false;
  }
  return true;
}

}  // namespace

TEST_CASE("tree progress reaches every step's total and leaves the results unchanged", "[tree]") {
  const int n = 60;
  const std::vector<float> poses = random_poses(n, 7);
  std::vector<const float*> ex;
  for (int i = 0; i < n; ++i) ex.push_back(&poses[static_cast<std::size_t>(i) * kPoseFloats]);
  for (const std::int64_t limit : {std::int64_t{50'000'000}, std::int64_t{1000}}) {
    INFO("exhaustive limit " << limit);  // 1000: the sampled path
    QuartetOptions plain;
    plain.exhaustive_limit = limit;
    plain.max_per_type = 5000;
    const std::vector<Quartet> expected = pose_quartets(ex, plain, nullptr);
    const UnrootedTree expected_tree = quartet_maxcut_tree(n, expected, MaxCutOptions{});

    std::map<std::string, Seen> seen;
    const auto record = [&](const TreeProgress& p) {
      Seen& s = seen[std::string(p.step)];
      s.monotone = s.monotone && p.done >= s.last_done && p.done <= p.total;
      s.last_done = p.done;
      s.last_total = p.total;
      ++s.calls;
    };
    QuartetOptions reported = plain;
    reported.progress = record;
    const std::vector<Quartet> got = pose_quartets(ex, reported, nullptr);
    CHECK(same(got, expected));
    MaxCutOptions cut;
    cut.progress = record;
    const UnrootedTree tree = quartet_maxcut_tree(n, got, cut);
    CHECK(tree.edges == expected_tree.edges);

    for (const std::string type : {"coordinates", "j2jd", "b2ba", "b2pa"}) {
      for (const std::string step : {"distances", "neighbours"}) {
        const Seen& s = seen["quartets " + type + ": " + step];
        CHECK(s.last_done == n);
        CHECK(s.last_total == n);
        CHECK(s.monotone);
      }
      const Seen& scan =
          seen["quartets " + type + (limit > 1000 ? ": pairs of pairs" : ": sampling")];
      CHECK(scan.calls > 0);
      CHECK(scan.monotone);
      if (limit > 1000) CHECK(scan.last_done == scan.last_total);
    }
    const Seen& cuts = seen["wqmc: cuts"];
    CHECK(cuts.last_total == n - 3);
    CHECK(cuts.last_done == n - 3);
    CHECK(cuts.monotone);
    CHECK(cuts.calls > n - 3);  // alpha steps report too
  }
}

TEST_CASE("the progress printer gives done/total, rate and time left, then the end", "[tree]") {
  std::vector<std::string> lines;
  TreeProgressPrinter quiet([&](const std::string& l) { lines.push_back(l); }, 3600);
  quiet(TreeProgress{"wqmc: cuts", 5, 10});
  quiet(TreeProgress{"wqmc: cuts", 10, 10});
  CHECK(lines.empty());  // nothing within the interval, and no end line for a step not shown
  TreeProgressPrinter every([&](const std::string& l) { lines.push_back(l); }, 0);
  every(TreeProgress{"wqmc: cuts", 0, 10});  // the step's first report: no rate yet
  std::this_thread::sleep_for(std::chrono::milliseconds(2));
  every(TreeProgress{"wqmc: cuts", 5, 10});
  every(TreeProgress{"wqmc: cuts", 10, 10});
  REQUIRE(lines.size() == 3);
  CHECK_THAT(lines[0], Contains("wqmc: cuts: 0/10 (0.0 %), 0/s, time left unknown"));
  CHECK_THAT(lines[1], Contains("wqmc: cuts: 5/10 (50.0 %), "));
  CHECK_THAT(lines[1], Contains("/s, about "));
  CHECK_THAT(lines[1], Contains(" left\n"));
  CHECK_THAT(lines[2], Contains("wqmc: cuts: 10/10 done in "));
}
