#include <catch2/catch.hpp>

#include <map>
#include <random>
#include <set>
#include <tuple>

#include "posetree/core/tree_layout.h"
#include "posetree/eval/hierarchical_kmeans.h"
#include "posetree/eval/neighbor_joining.h"
#include "posetree/eval/neighborhood_eval.h"
#include "posetree/tree/pose_features.h"
#include "posetree/tree/quartet_maxcut.h"
#include "posetree/tree/quartets.h"

using namespace posetree;

namespace {

// A random unrooted binary tree: leaves are inserted one by one on random edges.
UnrootedTree random_tree(int n, std::mt19937& rng) {
  UnrootedTree t;
  t.leaf_count = n;
  int next = n;
  const int c = next++;
  t.edges = {{c, 0}, {c, 1}, {c, 2}};
  for (int leaf = 3; leaf < n; ++leaf) {
    const std::size_t e = std::uniform_int_distribution<std::size_t>(0, t.edges.size() - 1)(rng);
    const int mid = next++;
    const auto [u, v] = t.edges[e];
    t.edges[e] = {u, mid};
    t.edges.push_back({mid, v});
    t.edges.push_back({mid, leaf});
  }
  t.node_count = next;
  return t;
}

// Every quartet of the tree with its true topology, weight 1.
std::vector<Quartet> all_quartets(const UnrootedTree& t) {
  const int n = t.leaf_count;
  const std::vector<int> dist = t.leaf_distances();
  std::vector<Quartet> out;
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        for (int d = c + 1; d < n; ++d) {
          if (displays_quartet(dist, n, a, b, c, d))
            out.push_back({a, b, c, d, 1});
          else if (displays_quartet(dist, n, a, c, b, d))
            out.push_back({a, c, b, d, 1});
          else
            out.push_back({a, d, b, c, 1});
        }
  return out;
}

}  // namespace

TEST_CASE("wQMC recovers a tree from all of its quartets", "[tree]") {
  std::mt19937 rng(3);
  for (int n : {4, 5, 9, 24}) {
    const UnrootedTree truth = random_tree(n, rng);
    REQUIRE(validate_tree(truth).ok());
    const std::vector<Quartet> q = all_quartets(truth);
    const UnrootedTree built = quartet_maxcut_tree(n, q, MaxCutOptions{});
    INFO("n = " << n);
    REQUIRE(validate_tree(built).ok());
    CHECK(satisfied_share(built, q) == 1.0);
  }
}

TEST_CASE("wQMC stays close to the tree when a tenth of the quartets are flipped", "[tree]") {
  std::mt19937 rng(5);
  const UnrootedTree truth = random_tree(20, rng);
  const std::vector<Quartet> clean = all_quartets(truth);
  std::vector<Quartet> noisy = clean;
  std::bernoulli_distribution flip(0.1);
  for (Quartet& q : noisy) {
    if (flip(rng)) q = {q.a, q.c, q.b, q.d, 1};
  }
  const UnrootedTree built = quartet_maxcut_tree(20, noisy, MaxCutOptions{});
  REQUIRE(validate_tree(built).ok());
  CHECK(satisfied_share(built, clean) > 0.95);
  // Weights matter: the flipped quartets, made light, are outvoted even at a 40% flip rate.
  std::vector<Quartet> weighted = clean;
  std::bernoulli_distribution often(0.4);
  for (Quartet& q : weighted) {
    if (often(rng)) q = {q.a, q.c, q.b, q.d, 0.2f};
  }
  CHECK(satisfied_share(quartet_maxcut_tree(20, weighted, MaxCutOptions{}), clean) > 0.95);
}

TEST_CASE("wQMC output is a valid tree for any input, and deterministic", "[tree]") {
  std::mt19937 rng(9);
  for (int n = 2; n <= 30; n += 7) {
    std::vector<Quartet> q;
    std::uniform_int_distribution<int> taxon(0, n - 1);
    for (int i = 0; i < 50 && n >= 4; ++i) {
      int v[4] = {taxon(rng), taxon(rng), taxon(rng), taxon(rng)};
      if (v[0] == v[1] || v[0] == v[2] || v[0] == v[3] || v[1] == v[2] || v[1] == v[3] ||
          v[2] == v[3])
        continue;
      q.push_back({v[0], v[1], v[2], v[3], 0.5f});
    }
    const UnrootedTree a = quartet_maxcut_tree(n, q, MaxCutOptions{});
    INFO("n = " << n);
    CHECK(validate_tree(a).ok());
    CHECK(quartet_maxcut_tree(n, q, MaxCutOptions{}).edges == a.edges);
  }
  CHECK(validate_tree(quartet_maxcut_tree(12, {}, MaxCutOptions{})).ok());
}

TEST_CASE("weighted quartets follow the formula of DESIGN.md", "[quartets]") {
  // Four points on a line: 0 and 1 close, 2 and 3 close, the groups 9 apart.
  const std::vector<float> x = {0, 1, 10, 11};
  QuartetOptions options;
  QuartetStats stats;
  const std::vector<Quartet> q = quartets_for_features(x, 1, options, &stats);
  CHECK(stats.candidate_pairs == 6);
  REQUIRE(q.size() == 1);
  CHECK((q[0].a == 0 && q[0].b == 1 && q[0].c == 2 && q[0].d == 3));
  // d1 = d2 = 1, bridge 9, both pairs mutual first neighbours (O = 1).
  CHECK(q[0].w == Approx(2 * (1 - 1.0 / 9) * 0.95));
  options.weighted = false;
  CHECK(quartets_for_features(x, 1, options, nullptr)[0].w == 1.0f);
  // The bridge must exceed R times both inner distances.
  options.ratio = 9.5;
  CHECK(quartets_for_features(x, 1, options, nullptr).empty());
  // Neighbour rank lowers the weight: with K = 1, 2 is not in 1's list... but 1 is in 0's.
  const std::vector<float> y = {0, 1, 10, 12, 30, 33};
  options = QuartetOptions{};
  options.neighbours = 1;
  for (const Quartet& t : quartets_for_features(y, 1, options, nullptr)) {
    CHECK(t.w > 0);
    CHECK(t.w <= 2 * 0.95f);
  }
}

TEST_CASE("quartet sampling keeps a seeded uniform subset", "[quartets]") {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> x(60 * 3);
  for (float& v : x) v = u(rng);
  QuartetOptions options;
  options.neighbours = 10;
  QuartetStats all_stats, some_stats;
  const std::vector<Quartet> all = quartets_for_features(x, 3, options, &all_stats);
  options.max_per_type = all_stats.reliable / 4;
  const std::vector<Quartet> some = quartets_for_features(x, 3, options, &some_stats);
  CHECK(some_stats.reliable == all_stats.reliable);
  CHECK(static_cast<double>(some.size()) == Approx(all.size() / 4.0).epsilon(0.1));
  CHECK(quartets_for_features(x, 3, options, nullptr).size() == some.size());
  options.threads = 1;
  const std::vector<Quartet> one_thread = quartets_for_features(x, 3, options, nullptr);
  REQUIRE(one_thread.size() == some.size());
  CHECK(one_thread.back().a == some.back().a);
  CHECK(format_quartets({{0, 1, 2, 3, 0.5f}}, {10, 20, 30, 40}) == "10,20|30,40:0.5\n");
}

TEST_CASE("neighbour joining on a textbook matrix", "[tree]") {
  // Saitou & Nei's example as on Wikipedia: a..e.
  const std::vector<double> d = {0, 5, 9, 9,  8, 5, 0, 10, 10, 9, 9, 10, 0,
                                 8, 7, 9, 10, 8, 0, 3, 8,  9,  7, 3, 0};
  const UnrootedTree t = neighbor_joining_tree(d, 5);
  REQUIRE(validate_tree(t).ok());
  const std::vector<int> dist = t.leaf_distances();
  CHECK(displays_quartet(dist, 5, 0, 1, 2, 3));  // ab|cd
  CHECK(displays_quartet(dist, 5, 0, 1, 3, 4));  // ab|de
  CHECK(displays_quartet(dist, 5, 0, 2, 3, 4));  // ac|de
  CHECK(displays_quartet(dist, 5, 1, 2, 3, 4));  // bc|de
  CHECK(to_newick(t, {10, 11, 12, 13, 14}).size() > 10);
}

TEST_CASE("Newick of a known tree", "[tree]") {
  UnrootedTree t;
  t.leaf_count = 4;
  t.node_count = 6;
  t.edges = {{4, 0}, {4, 1}, {4, 5}, {5, 2}, {5, 3}};
  REQUIRE(validate_tree(t).ok());
  CHECK(to_newick(t, {7, 8, 9, 10}) == "(7,8,(9,10));");
  t.edges.pop_back();
  CHECK_FALSE(validate_tree(t).ok());
}

TEST_CASE("pose features of a hand-made pose", "[features]") {
  float pose[kPoseFloats] = {};
  // Arms straight out, legs straight down, torso up (a T-pose facing +z).
  const float at[kJointCount][3] = {
      {0, 0, 0},          {0, 0.3f, 0},      {0, 0.5f, 0},        {0, 0.65f, 0},
      {0.19f, 0.5f, 0},   {0.47f, 0.5f, 0},  {0.72f, 0.5f, 0},    {-0.19f, 0.5f, 0},
      {-0.47f, 0.5f, 0},  {-0.72f, 0.5f, 0}, {0.11f, 0, 0},       {0.11f, -0.42f, 0},
      {0.11f, -0.83f, 0}, {-0.11f, 0, 0},    {-0.11f, -0.42f, 0}, {-0.11f, -0.83f, 0}};
  for (int j = 0; j < kJointCount; ++j)
    for (int k = 0; k < 3; ++k) pose[3 * j + k] = at[j][k];
  std::vector<float> f(static_cast<std::size_t>(feature_dimension(FeatureType::kJ2JD)));
  pose_features(pose, FeatureType::kJ2JD, f.data());
  // Pair (l_wrist, r_wrist) = (6, 9): index = sum_{i<6} (15 - i) + (9 - 6 - 1).
  CHECK(f[15 + 14 + 13 + 12 + 11 + 10 + 2] == Approx(1.44 / 1.8));
  f.resize(static_cast<std::size_t>(feature_dimension(FeatureType::kB2BA)));
  pose_features(pose, FeatureType::kB2BA, f.data());
  CHECK(f[0] == Approx(0.0).margin(1e-6));  // root-spine and spine-neck are parallel
  f.resize(static_cast<std::size_t>(feature_dimension(FeatureType::kB2PA)));
  pose_features(pose, FeatureType::kB2PA, f.data());
  for (float v : f) CHECK(std::abs(v) < 1e-5);  // every bone lies in the frontal plane
  pose[3 * kLWrist + 2] = 0.25f;                // the left forearm points forward
  pose[3 * kLWrist] = 0.47f;
  pose_features(pose, FeatureType::kB2PA, f.data());
  CHECK(std::abs(f[1]) > 0.5f);
}

TEST_CASE("hierarchical 2-means separates well-separated groups first", "[tree]") {
  // Two groups of three points far apart: the tree must have the split {0,1,2}|{3,4,5}.
  const std::vector<float> x = {0, 0, 0.1f, 0, 0, 0.2f, 10, 10, 10.1f, 10, 10, 10.3f};
  const UnrootedTree t = hierarchical_kmeans_tree(x, 2, 1);
  REQUIRE(validate_tree(t).ok());
  const std::vector<int> dist = t.leaf_distances();
  CHECK(displays_quartet(dist, 6, 0, 1, 3, 4));
  CHECK(displays_quartet(dist, 6, 1, 2, 4, 5));
  CHECK(displays_quartet(dist, 6, 0, 2, 3, 5));
}

TEST_CASE("rank distances and the average deviation D", "[eval]") {
  // Points on a line at 0, 1, 3, 7: ranks follow the distance order, ties share the lower rank.
  const std::vector<float> x = {0, 1, 3, 7};
  const std::vector<int> r = rank_distances(euclidean_distances(x, 1), 4);
  CHECK(r == std::vector<int>{0, 0, 1, 2, 0, 0, 1, 2, 1, 0, 0, 2, 2, 1, 0, 0});
  CHECK(average_deviation(r, r, 4, 3) == 0.0);
  // Reversed order 7, 3, 1, 0 keeps the same neighbours: D is 0 again.
  const std::vector<float> y = {7, 3, 1, 0};
  const std::vector<int> ry = rank_distances(euclidean_distances(y, 1), 4);
  std::vector<int> same(16);
  for (int p = 0; p < 4; ++p)
    for (int q = 0; q < 4; ++q) same[p * 4 + q] = ry[(3 - p) * 4 + (3 - q)];
  CHECK(average_deviation(r, same, 4, 2) == 0.0);
  // Swapping two points changes ranks: with s = 1 only each point's nearest neighbour counts.
  const std::vector<float> z = {0, 3, 1, 7};
  const std::vector<int> rz = rank_distances(euclidean_distances(z, 1), 4);
  // Checked against a direct Python transcription of Formula 7: D = 1.0 for s = 1 and 2.
  CHECK(average_deviation(r, rz, 4, 1) == Approx(1.0));
  CHECK(average_deviation(r, rz, 4, 2) == Approx(1.0));
  CHECK(average_deviation(r, rz, 4, 1) == Approx(average_deviation(rz, r, 4, 1)));
}

TEST_CASE("PCA keeps the two directions of largest spread", "[eval]") {
  // Points spread along x (large) and y (small), none along z.
  const std::vector<float> x = {-4, 0, 0, 4, 0, 0, 0, -1, 0, 0, 1, 0};
  const std::vector<float> p = pca_2d(x, 3);
  CHECK(std::abs(p[0]) == Approx(4));
  CHECK(std::abs(p[1]) == Approx(0).margin(1e-5));
  CHECK(std::abs(p[5]) == Approx(1));
}

TEST_CASE("tree layouts: unit edges, leaves evenly on the circle", "[layout]") {
  std::mt19937 rng(21);
  const UnrootedTree t = random_tree(30, rng);
  const std::vector<Point2> eq = equal_angle_layout(t);
  for (const auto& [u, v] : t.edges) {
    CHECK(std::hypot(eq[u].x - eq[v].x, eq[u].y - eq[v].y) == Approx(1.0));
  }
  const std::vector<Point2> radial = radial_leaf_layout(t);
  std::vector<double> angles;
  for (int leaf = 0; leaf < 30; ++leaf) {
    CHECK(std::hypot(radial[leaf].x, radial[leaf].y) == Approx(1.0));
    angles.push_back(std::atan2(radial[leaf].y, radial[leaf].x));
  }
  std::sort(angles.begin(), angles.end());
  for (std::size_t i = 1; i < angles.size(); ++i)
    CHECK(angles[i] - angles[i - 1] == Approx(2 * 3.14159265358979 / 30));
  for (int v = 30; v < t.node_count; ++v) CHECK(std::hypot(radial[v].x, radial[v].y) < 1.0);
}

TEST_CASE("Newick round trip and malformed Newick", "[newick]") {
  std::mt19937 rng(33);
  const UnrootedTree t = random_tree(17, rng);
  std::vector<std::int64_t> labels;
  for (int i = 0; i < 17; ++i) labels.push_back(1000 + 7 * i);
  Result<LabelledTree> back = parse_newick(to_newick(t, labels), "t.nwk");
  REQUIRE(back.ok());
  REQUIRE(back.value().labels.size() == 17);
  // Same topology: every quartet agrees (leaves matched through their labels).
  const std::vector<int> d0 = t.leaf_distances();
  const std::vector<int> d1 = back.value().tree.leaf_distances();
  std::vector<int> at(17);
  for (int i = 0; i < 17; ++i) at[(back.value().labels[i] - 1000) / 7] = i;
  for (int a = 0; a < 17; ++a)
    for (int b = 0; b < 17; ++b) CHECK(d0[a * 17 + b] == d1[at[a] * 17 + at[b]]);
  // Rooted input with branch lengths is unrooted.
  Result<LabelledTree> rooted = parse_newick("((1:0.5,2:1e-3):2,(3,4)0.9:1);", "r.nwk");
  REQUIRE(rooted.ok());
  CHECK(rooted.value().tree.node_count == 6);
  CHECK(displays_quartet(rooted.value().tree.leaf_distances(), 4, 0, 1, 2, 3));
  for (const char* bad :
       {"((1,2),(3,4)", "((1,2),(3,4));;", "(1,,2);", "((1,2),x);", "(1,2,3,(4));", ")1;"}) {
    INFO(bad);
    Result<LabelledTree> r = parse_newick(bad, "bad.nwk");
    CHECK_FALSE(r.ok());
    if (!r.ok()) CHECK_THAT(r.error().message, Catch::Matchers::Contains("bad.nwk"));
  }
}

TEST_CASE("quartets drawn at random when pairs of pairs are too many to test", "[quartets]") {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> x(80 * 3);
  for (float& v : x) v = u(rng);
  QuartetOptions options;
  options.neighbours = 8;
  QuartetStats exact;
  const std::vector<Quartet> all = quartets_for_features(x, 3, options, &exact);
  CHECK_FALSE(exact.estimated);
  options.exhaustive_limit = 1000;
  options.max_per_type = exact.reliable / 5;
  QuartetStats drawn;
  const std::vector<Quartet> some = quartets_for_features(x, 3, options, &drawn);
  CHECK(drawn.estimated);
  CHECK(static_cast<double>(drawn.reliable) ==
        Approx(static_cast<double>(exact.reliable)).epsilon(0.05));
  CHECK(static_cast<std::int64_t>(some.size()) == options.max_per_type);
  // Every drawn quartet is one of the exhaustive set, with the same weight, and none twice.
  std::map<std::tuple<int, int, int, int>, float> known;
  for (const Quartet& q : all) known[{q.a, q.b, q.c, q.d}] = q.w;
  std::set<std::tuple<int, int, int, int>> seen;
  for (const Quartet& q : some) {
    const auto key = std::make_tuple(q.a, q.b, q.c, q.d);
    REQUIRE(known.count(key));
    CHECK(known[key] == q.w);
    CHECK(seen.insert(key).second);
  }
  options.threads = 1;
  const std::vector<Quartet> again = quartets_for_features(x, 3, options, nullptr);
  REQUIRE(again.size() == some.size());
  for (std::size_t i = 0; i < some.size(); ++i)
    CHECK((again[i].a == some[i].a && again[i].d == some[i].d));
}
