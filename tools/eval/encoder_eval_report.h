// What `posetree-eval encoder` reports (ELS against DTW on held-out takes, seed section 4.3),
// and its two forms: the JSON object and the text summary.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "posetree/eval/encoder_eval.h"

namespace posetree {

// Ranking one query window against the others: seconds by DTW and by ELS (the window encoded
// alone, then distances to stored codes and a sort; els_index is that last part alone).
struct RankingTiming {
  double dtw = 0, els = 0, els_index = 0;
  int others = 0, queries = 0;
};

struct EncoderEvalReport {
  int every = 5;  // take k held out when k % every == every - 1
  std::string train_rig, eval_rig, normalize, train_as, eval_as;
  std::vector<std::string> train_takes, held_out_takes;
  std::int64_t train_frames = 0, held_out_frames = 0;
  int windows = 0;
  int context = 0;  // a window is 2 * context + 1 frames
  std::map<std::string, int> label_counts;
  nlohmann::json els_model, beta0_model;  // how each model was obtained
  double spearman = 0, spearman_beta0 = 0;
  std::size_t pairs = 0;
  bool same_clip = false;
  std::vector<double> recall_levels;
  encoder_eval::RecallPrecision dtw, els, els_beta0;
  RankingTiming timing;
  double dtw_matrix_seconds = 0, seconds = 0, peak_rss_mib = 0;
};

nlohmann::json report_json(const EncoderEvalReport& r);
// The summary on stdout, beside the seed's figures.
void print_report(const EncoderEvalReport& r);

}  // namespace posetree
