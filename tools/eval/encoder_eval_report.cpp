#include "encoder_eval_report.h"

#include <cmath>
#include <cstdio>

namespace posetree {
namespace {

// Seed figures (section 4.3, Figures 23 and 24).
constexpr double kSeedSpearman = 0.908;
constexpr double kSeedPrecisionDtw = 0.8689;  // at recall 0.55
constexpr double kSeedPrecisionEls = 0.8222;
constexpr double kSeedPrecisionBeta0 = 0.7598;

double precision_at(const encoder_eval::RecallPrecision& rp, double recall) {
  for (std::size_t i = 0; i < rp.recall.size(); ++i) {
    if (std::abs(rp.recall[i] - recall) < 1e-9) return rp.precision[i];
  }
  return std::nan("");
}

nlohmann::json curve(const encoder_eval::RecallPrecision& rp) {
  return nlohmann::json{{"precision", rp.precision},
                        {"mean_average_precision", rp.mean_average_precision}};
}

}  // namespace

nlohmann::json report_json(const EncoderEvalReport& r) {
  const RankingTiming& t = r.timing;
  return {{"split",
           {{"rule", "distinct takes sorted by name; take k held out when k % " +
                         std::to_string(r.every) + " == " + std::to_string(r.every - 1)},
            {"train_rig", r.train_rig},
            {"eval_rig", r.eval_rig},
            {"normalize", r.normalize},
            {"train_as", r.train_as},
            {"eval_as", r.eval_as},
            {"train_takes", r.train_takes},
            {"held_out_takes", r.held_out_takes},
            {"train_frames", r.train_frames},
            {"held_out_frames", r.held_out_frames}}},
          {"windows", r.windows},
          {"window_frames", 2 * r.context + 1},
          {"labels", r.label_counts},
          {"models", {{"els", r.els_model}, {"els_beta0", r.beta0_model}}},
          {"spearman",
           {{"els_dtw", r.spearman},
            {"els_beta0_dtw", r.spearman_beta0},
            {"pairs", r.pairs},
            {"seed", kSeedSpearman}}},
          {"recall_precision",
           {{"queries", r.els.queries},
            {"same_clip_candidates", r.same_clip},
            {"recall", r.recall_levels},
            {"dtw", curve(r.dtw)},
            {"els", curve(r.els)},
            {"els_beta0", curve(r.els_beta0)},
            {"seed_at_recall_0.55",
             {{"dtw", kSeedPrecisionDtw},
              {"els", kSeedPrecisionEls},
              {"els_beta0", kSeedPrecisionBeta0}}}}},
          {"ranking",
           {{"others", t.others},
            {"queries", t.queries},
            {"dtw_seconds", t.dtw},
            {"els_seconds", t.els},
            {"els_seconds_codes_stored", t.els_index},
            {"seed", {{"fastdtw_seconds", 14.7}, {"els_seconds_below", 0.1}}}}},
          {"dtw_matrix_seconds", r.dtw_matrix_seconds},
          {"seconds", r.seconds},
          {"peak_rss_mib", r.peak_rss_mib}};
}

void print_report(const EncoderEvalReport& r) {
  std::printf("split: %zu training takes (%lld frames), %zu held out (%lld frames): every %dth\n",
              r.train_takes.size(), static_cast<long long>(r.train_frames), r.held_out_takes.size(),
              static_cast<long long>(r.held_out_frames), r.every);
  std::printf("held out:");
  for (const std::string& s : r.held_out_takes) std::printf(" %s", s.c_str());
  std::printf("\n%d windows of %d frames; labels:", r.windows, 2 * r.context + 1);
  for (const auto& [label, count] : r.label_counts) std::printf(" %s %d,", label.c_str(), count);
  std::printf("\n\nSpearman vs DTW over %zu pairs: ELS %.3f, ELS beta=0 %.3f (seed: ELS %.3f)\n\n",
              r.pairs, r.spearman, r.spearman_beta0, kSeedSpearman);
  std::printf("recall-precision, %d queries (candidates %s):\n", r.els.queries,
              r.same_clip ? "all other windows" : "windows of other takes");
  std::printf("%7s %7s %7s %9s\n", "recall", "DTW", "ELS", "ELS b=0");
  const std::vector<double>& levels = r.recall_levels;
  for (std::size_t i = 1; i < levels.size(); i += 2) {
    std::printf("%7.2f %7.3f %7.3f %9.3f\n", levels[i], r.dtw.precision[i], r.els.precision[i],
                r.els_beta0.precision[i]);
    if (std::abs(levels[i] - 0.5) < 1e-9) {
      std::printf("%7.2f %7.3f %7.3f %9.3f   (seed: %.4f %.4f %.4f)\n", 0.55,
                  precision_at(r.dtw, 0.55), precision_at(r.els, 0.55),
                  precision_at(r.els_beta0, 0.55), kSeedPrecisionDtw, kSeedPrecisionEls,
                  kSeedPrecisionBeta0);
    }
  }
  std::printf("%7s %7.3f %7.3f %9.3f\n\n", "mAP", r.dtw.mean_average_precision,
              r.els.mean_average_precision, r.els_beta0.mean_average_precision);
  const RankingTiming& t = r.timing;
  std::printf(
      "rank one window against %d (mean of %d, one thread): DTW %.3f s, ELS %.5f s (window "
      "encoded %.5f s + distances and sort %.6f s); seed: fastDTW 14.7 s, ELS < 0.1 s\n",
      t.others, t.queries, t.dtw, t.els, t.els - t.els_index, t.els_index);
  std::printf("total %.0f s, peak memory %.0f MiB\n", r.seconds, r.peak_rss_mib);
}

}  // namespace posetree
