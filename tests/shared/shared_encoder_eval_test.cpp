// posetree-eval encoder's pieces on the CMU data in ../shared/data (skipped, exit 77, without it):
// the split, the real annotation rows, and a small end-to-end run.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "posetree/encoder/codes.h"
#include "posetree/encoder/trainer.h"
#include "posetree/eval/encoder_eval.h"
#include "test_support.h"

using namespace posetree;
using namespace posetree::encoder_eval;

namespace {

std::vector<std::string> names(const std::vector<Take>& takes) {
  std::vector<std::string> out;
  for (const Take& t : takes) out.push_back(t.name);
  return out;
}

const Take& find_take(const std::vector<Take>& takes, const std::string& name) {
  auto it = std::find_if(takes.begin(), takes.end(), [&](const Take& t) { return t.name == name; });
  REQUIRE(it != takes.end());
  return *it;
}

}  // namespace

TEST_CASE("shared: encoder eval split indexes each take once and holds out every 5th",
          "[shared][encoder]") {
  const std::string cmu = test::shared_data_or_skip() + "/cmu";
  Result<std::vector<Take>> takes = distinct_takes(cmu);
  REQUIRE(takes.ok());
  // 28 AMC trials + 57 Daz BVH - 6 Daz takes that are also AMC + 2 Motionbuilder BVH that are AMC.
  CHECK(takes.value().size() == 80);
  const std::vector<std::string> all = names(takes.value());
  CHECK(std::is_sorted(all.begin(), all.end()));
  CHECK(std::adjacent_find(all.begin(), all.end()) == all.end());
  CHECK(find_take(takes.value(), "02_01").path.find("asf-amc/02/02_01.amc") != std::string::npos);
  CHECK(find_take(takes.value(), "01_01").skip_frames == 0);
  CHECK(find_take(takes.value(), "05_01").path.find("bvh-daz") != std::string::npos);
  CHECK(find_take(takes.value(), "05_01").skip_frames == 1);
  const TakeSplit split = split_takes(takes.value(), 5);
  CHECK(split.held_out.size() == 16);
  CHECK(split.train.size() == 64);
  const std::vector<std::string> held = names(split.held_out);
  CHECK(held[0] == "01_05");
  CHECK(held[1] == "01_10");
  CHECK(held[2] == "02_01");
}

TEST_CASE("shared: encoder eval reads the CMU action annotations at 30 fps", "[shared][encoder]") {
  const std::string cmu = test::shared_data_or_skip() + "/cmu";
  auto actions = read_action_annotations(cmu + "/action-annotations-24fps.csv", 30);
  REQUIRE(actions.ok());
  // 01_01 row: turn "208 - 248,384 - 428" at 24 fps: 8.625 s .. 10.333 s and 15.958 s .. 17.833 s.
  const std::vector<ActionRange>& r = actions.value().at("01_01");
  REQUIRE(r.size() == 2);
  CHECK(r[0].action == "turn");
  CHECK(r[0].first == 259);
  CHECK(r[0].last == 309);
  CHECK(r[1].first == 479);
  CHECK(r[1].last == 534);
  // 02_06 "2-430" in the pick up column (no spaces); 10_04 walk "15 - 110".
  REQUIRE(actions.value().at("02_06").size() == 1);
  CHECK(actions.value().at("02_06")[0].action == "pick up");
  CHECK(actions.value().at("02_06")[0].first == 2);
  CHECK(actions.value().at("02_06")[0].last == 537);
  CHECK(actions.value().at("10_04")[0].action == "walk");
  CHECK(actions.value().at("10_04")[0].first == 18);
  CHECK(actions.value().at("01_14").empty());
  auto descriptions = read_description_categories(cmu + "/descriptions.csv");
  REQUIRE(descriptions.ok());
  CHECK(descriptions.value().at("01_05") == "climb");
  CHECK(descriptions.value().at("02_10") == "wash self");
  CHECK(descriptions.value().at("13_41") == "jump");
}

TEST_CASE("shared: encoder eval end to end on a few takes: ELS follows DTW", "[shared][encoder]") {
  const std::string cmu = test::shared_data_or_skip() + "/cmu";
  Result<std::vector<Take>> takes = distinct_takes(cmu);
  REQUIRE(takes.ok());
  std::vector<Take> train, held;
  for (const char* n : {"07_01", "09_01", "16_01"}) train.push_back(find_take(takes.value(), n));
  for (const char* n : {"02_01", "07_05", "09_03", "13_41"}) {
    held.push_back(find_take(takes.value(), n));
  }
  Result<PoseSet> train_set = import_takes(train);
  REQUIRE(train_set.ok());
  Result<PoseSet> held_set = import_takes(held);
  REQUIRE(held_set.ok());

  encoder::TrainOptions o;
  o.config.hidden = 16;
  o.config.decoder_width = 32;
  o.epochs = 4;
  o.batch_segments = 2;
  std::vector<encoder::ClipSpan> spans;
  for (const ClipRecord& c : train_set.value().clips)
    spans.push_back({c.first_frame, c.frame_count});
  Result<encoder::EncoderModel<float>> model =
      encoder::train_encoder(train_set.value().poses.data(), train_set.value().frame_count(), spans,
                             o, [](const encoder::EpochReport&) {});
  REQUIRE(model.ok());

  const PoseSet& set = held_set.value();
  std::vector<Window> windows = choose_windows(set, 60, 30);
  REQUIRE(windows.size() == 60);
  auto actions = read_action_annotations(cmu + "/action-annotations-24fps.csv", 30);
  auto descriptions = read_description_categories(cmu + "/descriptions.csv");
  REQUIRE(actions.ok());
  REQUIRE(descriptions.ok());
  label_windows(set, actions.value(), descriptions.value(), windows);
  for (const Window& w : windows) {
    const std::string& take = set.clips[w.clip].name;
    const std::string want = take == "09_03" ? "run" : take == "13_41" ? "jump" : "walk";
    INFO(take << " frame " << w.local_centre);
    CHECK(w.labels == std::vector<std::string>{want});
  }

  spans.clear();
  for (const ClipRecord& c : set.clips) spans.push_back({c.first_frame, c.frame_count});
  Result<std::vector<float>> codes = encoder::encode_frames(model.value(), set.poses.data(),
                                                            set.frame_count(), kPoseFloats, spans);
  REQUIRE(codes.ok());
  const std::vector<double> els = els_matrix(codes.value(), 128, windows);
  Result<std::vector<double>> dtw = dtw_matrix(set, windows, 30, 2);
  REQUIRE(dtw.ok());
  const int n = static_cast<int>(windows.size());
  const double rho = spearman(upper_triangle(els, n), upper_triangle(dtw.value(), n));
  CHECK(rho > 0.4);
  // The same distances paired with the wrong windows' codes lose that agreement.
  std::vector<Window> shifted = windows;
  for (int i = 0; i < n; ++i) shifted[i] = windows[(7 * i) % n];
  const double wrong = spearman(upper_triangle(els_matrix(codes.value(), 128, shifted), n),
                                upper_triangle(dtw.value(), n));
  CHECK(wrong < rho - 0.2);

  // Walks of 02_01 and 07_05 find each other; the run and the jump have no other take to find.
  const RecallPrecision rp = recall_precision(dtw.value(), windows, false, {0.5, 1.0});
  int walks = 0;
  for (const Window& w : windows) walks += w.labels[0] == "walk";
  CHECK(rp.queries == walks);
  // Chance precision: a walk query's candidates are all other takes' windows.
  CHECK(rp.precision[0] > 0.8);

  // A window encoded on its own (what a client sends) gives a finite code of the model's size.
  Result<std::vector<float>> alone = encode_window(model.value(), set, windows[0], 30);
  REQUIRE(alone.ok());
  CHECK(alone.value().size() == 128);
  CHECK(std::all_of(alone.value().begin(), alone.value().end(),
                    [](float v) { return std::isfinite(v); }));
}
