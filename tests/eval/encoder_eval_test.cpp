// The encoder evaluation's pieces on hand-computed examples: CSV, 24 -> 30 fps ranges, labels,
// windows, Spearman with ties, and recall-precision of a ranking worked out by hand.
#include <catch2/catch.hpp>

#include <cmath>

#include "posetree/eval/encoder_eval.h"
#include "test_support.h"

using namespace posetree;
using namespace posetree::encoder_eval;

TEST_CASE("encoder eval: CSV with quoted commas, doubled quotes and CRLF", "[encoder][eval]") {
  Result<std::vector<CsvRecord>> csv =
      parse_csv("a,b,c\r\n01_01,\"208 - 248,384 - 428\",\r\n\n\"say \"\"hi\"\"\",x,y", "t.csv");
  REQUIRE(csv.ok());
  REQUIRE(csv.value().size() == 3);
  CHECK(csv.value()[1].fields == std::vector<std::string>{"01_01", "208 - 248,384 - 428", ""});
  CHECK(csv.value()[2].line == 4);
  CHECK(csv.value()[2].fields[0] == "say \"hi\"");
  Result<std::vector<CsvRecord>> open = parse_csv("a,b\n1,\"2\n3", "bad.csv");
  REQUIRE_FALSE(open.ok());
  CHECK(open.error().message.find("bad.csv:2") != std::string::npos);
}

TEST_CASE("encoder eval: 24 fps frame ranges in 30 fps frames", "[encoder][eval]") {
  // 24 fps frame 208 (1-based) starts at 207 / 24 = 8.625 s = 30 fps frame 258.75, so the first
  // whole 30 fps frame is 259; frame 248 ends at 248 / 24 s = frame 310, exclusive.
  ActionRange r = convert_24fps_range(208, 248, 30);
  CHECK(r.first == 259);
  CHECK(r.last == 309);
  // Frame 1 starts at 0 s; frames 1-4 end at 1/6 s = 30 fps frame 5 (exclusive).
  r = convert_24fps_range(1, 4, 30);
  CHECK(r.first == 0);
  CHECK(r.last == 4);
  // At 24 fps itself the range is the same frames, 0-based.
  r = convert_24fps_range(5, 9, 24);
  CHECK(r.first == 4);
  CHECK(r.last == 8);
}

TEST_CASE("encoder eval: action annotations and descriptions, and their errors",
          "[encoder][eval]") {
  const std::string header = "file,time, ,1 - check watch,2 - walk,3 - pick up,\n";
  const std::string good = test::write_temp_file(
      "eval/actions.csv",
      header + "01_01,0:00:23,,,\"208 - 248, 384-428\",,\n02_01,0:00:03,,,,,x\n");
  auto actions = read_action_annotations(good, 30);
  REQUIRE(actions.ok());
  const std::vector<ActionRange>& r = actions.value().at("01_01");
  REQUIRE(r.size() == 2);
  CHECK(r[0].action == "walk");
  CHECK(r[0].first == 259);
  CHECK(r[1].first == 479);
  CHECK(r[1].last == 534);
  CHECK(actions.value().at("02_01").empty());

  const std::string bad = test::write_temp_file(
      "eval/bad_actions.csv", header + "01_01,0:00:23,,,1 - 5,,\n01_02,0:00:01,,,,7 to 9,\n");
  auto refused = read_action_annotations(bad, 30);
  REQUIRE_FALSE(refused.ok());
  CHECK(refused.error().message.find("bad_actions.csv:3") != std::string::npos);
  const std::string backwards =
      test::write_temp_file("eval/backwards.csv", header + "01_01,0:00:23,,,9 - 5,,\n");
  REQUIRE_FALSE(read_action_annotations(backwards, 30).ok());
  const std::string short_row =
      test::write_temp_file("eval/short.csv", header + "01_01,0:00:23,,\n");
  auto short_refused = read_action_annotations(short_row, 30);
  REQUIRE_FALSE(short_refused.ok());
  CHECK(short_refused.error().message.find("short.csv:2") != std::string::npos);

  CHECK(description_category("playground - climb, hang, swing") == "climb");
  CHECK(description_category("Wash self") == "wash self");
  CHECK(description_category("basketball - forward dribble, 90-degree left turns") ==
        "forward dribble");
  const std::string desc = test::write_temp_file(
      "eval/desc.csv",
      "motion_id,short_label,long_label\n01_05,climb,\"playground - climb, go\"\n");
  auto d = read_description_categories(desc);
  REQUIRE(d.ok());
  CHECK(d.value().at("01_05") == "climb");
  const std::string bad_desc =
      test::write_temp_file("eval/bad_desc.csv", "motion_id,short_label,long_label\n01_05,x\n");
  auto bd = read_description_categories(bad_desc);
  REQUIRE_FALSE(bd.ok());
  CHECK(bd.error().message.find("bad_desc.csv:2") != std::string::npos);
}

TEST_CASE("encoder eval: windows lie inside their clips and take labels at the centre",
          "[encoder][eval]") {
  PoseSet set;
  set.clips = {{"01_01", "", 0, 70, 30}, {"02_01", "", 70, 50, 30}, {"03_01", "", 120, 64, 30}};
  set.poses.assign(184 * kPoseFloats, 0.0f);
  // Context 30: clip 0 has centres 30..39, clip 1 none, clip 2 centres 30..33 (14 in all).
  std::vector<Window> all = choose_windows(set, 0, 30);
  REQUIRE(all.size() == 14);
  CHECK(all.front().centre == 30);
  CHECK(all[9].centre == 39);
  CHECK(all[10].clip == 2);
  CHECK(all[10].centre == 150);
  CHECK(all.back().local_centre == 33);
  std::vector<Window> some = choose_windows(set, 7, 30);
  REQUIRE(some.size() == 7);
  for (std::size_t i = 0; i < some.size(); ++i) CHECK(some[i].centre == all[2 * i + 1].centre);

  std::map<std::string, std::vector<ActionRange>> actions;
  actions["01_01"] = {{"turn", 0, 34}, {"walk", 33, 100}};
  std::map<std::string, std::string> descriptions = {{"01_01", "climb"}, {"03_01", "walk"}};
  label_windows(set, actions, descriptions, all);
  CHECK(all[0].labels == std::vector<std::string>{"turn"});          // centre 30
  CHECK(all[3].labels == std::vector<std::string>{"turn", "walk"});  // centre 33
  CHECK(all[9].labels == std::vector<std::string>{"walk"});          // centre 39
  CHECK(all[10].labels == std::vector<std::string>{"walk"});         // from the description
  set.clips[2].name = "99_99";
  label_windows(set, actions, descriptions, all);
  CHECK(all[10].labels.empty());
}

TEST_CASE("encoder eval: Spearman with ties against a hand computation", "[encoder][eval]") {
  // Ranks of b: 1 2 3.5 5 3.5; against 1..5 that is 8 / sqrt(10 * 9.5).
  CHECK(spearman({1, 2, 3, 4, 5}, {5, 6, 7, 8, 7}) == Approx(8 / std::sqrt(95.0)).epsilon(1e-12));
  CHECK(spearman({1, 2, 3}, {30, 20, 10}) == Approx(-1.0));
  CHECK(spearman({1, 4, 9, 16}, {1, 2, 3, 4}) == Approx(1.0));  // monotone, not linear
  CHECK(std::isnan(spearman({1, 1, 1}, {1, 2, 3})));
  const std::vector<double> m = {0, 1, 2, 1, 0, 3, 2, 3, 0};
  CHECK(upper_triangle(m, 3) == std::vector<double>{1, 2, 3});
}

TEST_CASE("encoder eval: recall-precision of a ranking worked out by hand", "[encoder][eval]") {
  // Labels A A B A; distances d01 .5, d02 1, d03 2, d12 1, d13 4, d23 5.
  const std::vector<double> d = {0, .5, 1, 2, .5, 0, 1, 4, 1, 1, 0, 5, 2, 4, 5, 0};
  std::vector<Window> w(4);
  for (int i = 0; i < 4; ++i) w[i].clip = i;
  w[0].labels = w[1].labels = w[3].labels = {"A"};
  w[2].labels = {"B"};
  // w0: w1 hit, w2, w3 hit -> precisions 1, 2/3; w1: w0 hit, w2, w3 hit -> 1, 2/3;
  // w3: w0, w1 hits -> 1, 1; w2 has nothing relevant and is no query.
  RecallPrecision rp = recall_precision(d, w, false, {0.5, 1.0});
  CHECK(rp.queries == 3);
  CHECK(rp.precision[0] == Approx(1.0));
  CHECK(rp.precision[1] == Approx((2.0 / 3 + 2.0 / 3 + 1) / 3));
  CHECK(rp.mean_average_precision == Approx((5.0 / 6 + 5.0 / 6 + 1) / 3));
  // w1 and w3 in one clip: they no longer rank each other, so each finds its one hit first.
  w[3].clip = 1;
  rp = recall_precision(d, w, false, {0.5, 1.0});
  CHECK(rp.queries == 3);
  CHECK(rp.precision[1] == Approx((2.0 / 3 + 1 + 1) / 3));
  rp = recall_precision(d, w, true, {0.5, 1.0});
  CHECK(rp.precision[1] == Approx((2.0 / 3 + 2.0 / 3 + 1) / 3));
}

TEST_CASE("encoder eval: a subset of whole clips spread over the set, about N frames",
          "[encoder][eval]") {
  PoseSet set;
  for (int k = 0; k < 9; ++k) {
    set.clips.push_back({"c" + std::to_string(k), "", 100 * k, 100, 30});
  }
  set.poses.resize(900 * kPoseFloats);
  for (std::size_t i = 0; i < set.poses.size(); ++i) set.poses[i] = static_cast<float>(i);
  const PoseSet third = spread_subset(set, 300);
  REQUIRE(third.clips.size() == 3);
  // Every third clip (each kept once the share of the frames seen passes half of it), re-based,
  // with its own poses.
  CHECK(third.clips[0].name == "c1");
  CHECK(third.clips[1].name == "c4");
  CHECK(third.clips[2].name == "c7");
  CHECK(third.clips[1].first_frame == 100);
  CHECK(third.poses[100 * kPoseFloats] == set.poses[400 * kPoseFloats]);
  CHECK(third.frame_count() == 300);
  CHECK(spread_subset(set, 5000).clips.size() == 9);
}

TEST_CASE("encoder eval: the same takes read from another rig's files", "[encoder][eval]") {
  const std::string dir = test::make_temp_dir("takes-in-rig");
  test::write_temp_file("takes-in-rig/asf-amc/02/02_01.amc", "");
  test::write_temp_file("takes-in-rig/asf-amc/02/02_02.amc", "");
  test::write_temp_file("takes-in-rig/bvh-daz/02/02_01.bvh", "");
  test::write_temp_file("takes-in-rig/bvh-mb/01_01.bvh", "");
  const std::vector<Take> takes = {{"01_01", dir + "/asf-amc/01/01_01.amc", 0},
                                   {"02_01", dir + "/asf-amc/02/02_01.amc", 0},
                                   {"02_02", dir + "/asf-amc/02/02_02.amc", 0}};
  const std::vector<Take> daz = takes_in_rig(takes, dir, "daz");
  REQUIRE(daz.size() == 1);
  CHECK(daz[0].name == "02_01");
  CHECK(daz[0].path == dir + "/bvh-daz/02/02_01.bvh");
  CHECK(daz[0].skip_frames == 1);  // the BVH's added T-pose frame
  CHECK(take_rig(daz[0]) == "daz");
  const std::vector<Take> mb = takes_in_rig(takes, dir, "mb");
  REQUIRE(mb.size() == 1);
  CHECK(mb[0].path == dir + "/bvh-mb/01_01.bvh");
  const std::vector<Take> asf = takes_in_rig(daz, dir, "asf");
  REQUIRE(asf.size() == 1);
  CHECK(asf[0].path == dir + "/asf-amc/02/02_01.amc");
  CHECK(asf[0].skip_frames == 0);
}

TEST_CASE("encoder eval: takes left out by name prefix, the rest in order", "[encoder][eval]") {
  const std::vector<Take> takes = {{"01_01", "a", 0},
                                   {"01_10", "b", 0},
                                   {"02_01", "c", 0},
                                   {"10_01", "d", 0},
                                   {"13_41", "e", 0}};
  std::vector<std::string> names;
  for (const Take& t : takes_without_prefixes(takes, {"01_", "13"})) names.push_back(t.name);
  CHECK(names == std::vector<std::string>{"02_01", "10_01"});
  CHECK(takes_without_prefixes(takes, {}).size() == takes.size());
  CHECK(takes_without_prefixes(takes, {""}).empty());  // every name starts with ""
}
