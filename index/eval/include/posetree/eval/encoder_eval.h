// The seed's evaluation of the pose-context encoder (section 4.3) on CMU takes held out from
// training: Spearman correlation of ELS with DTW, recall-precision of KNN ranking with relevance
// from action labels, and the time to rank one window against the others.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/pose_set.h"
#include "posetree/core/result.h"
#include "posetree/encoder/model.h"

namespace posetree::encoder_eval {

// One CSV record and the line it starts on (1-based).
struct CsvRecord {
  int line = 0;
  std::vector<std::string> fields;
};

// RFC 4180: commas, double-quoted fields with "" inside, CRLF or LF; an unterminated quote is an
// error naming the file and line.
Result<std::vector<CsvRecord>> parse_csv(std::string_view text, const std::string& path);

// One recording of ../shared/data/cmu: "02_01" from asf-amc/02/02_01.amc, or from a BVH whose
// first frame (an added T-pose) is dropped.
struct Take {
  std::string name;
  std::string path;
  std::size_t skip_frames = 0;
};

// Every distinct take, sorted by name: all ASF/AMC trials, then the BVH trials (bvh-daz, bvh-mb)
// whose name no AMC trial has (the same take in two formats is indexed once, as AMC).
Result<std::vector<Take>> distinct_takes(const std::string& cmu_dir);

// The rig a take was recorded in: "asf" (ASF/AMC), "daz" (bvh-daz), "mb" (bvh-mb), else "other".
std::string take_rig(const Take& take);

// The takes of one rig, in order ("all": every take).
std::vector<Take> takes_of_rig(const std::vector<Take>& takes, std::string_view rig);

// The takes whose name starts with none of `prefixes` ("01_": CMU subject 1), in order, so a
// training set can leave out content (subject 1's playground climbs) while the rig stays.
std::vector<Take> takes_without_prefixes(const std::vector<Take>& takes,
                                         const std::vector<std::string>& prefixes);

// The same takes recorded in another rig: each take's file in `rig`'s folder of `cmu_dir`
// ("asf": asf-amc/SUBJECT/NAME.amc, "daz": bvh-daz/SUBJECT/NAME.bvh, "mb": bvh-mb), where one
// exists; takes without one are left out. Separates the rig from what the takes show.
std::vector<Take> takes_in_rig(const std::vector<Take>& takes, const std::string& cmu_dir,
                               std::string_view rig);

// Take k of the sorted list (0-based) is held out when k % every == every - 1.
struct TakeSplit {
  std::vector<Take> train;
  std::vector<Take> held_out;
};
TakeSplit split_takes(const std::vector<Take>& takes, int every);

// Imports takes (30 fps) into one pose set whose clips are named after the takes, normalized
// by `normalization` ("directions", "retarget" or "rest"; README, "Rest pose").
Result<PoseSet> import_takes(const std::vector<Take>& takes, double fps = 30,
                             std::string_view normalization = "directions");

// About `frames` frames of whole clips spread evenly over the set, in order (for a third of its
// frames, about every third clip): a rig's training set cut to another's size.
PoseSet spread_subset(const PoseSet& set, std::int64_t frames);

// A labelled stretch of a take in frames at the import rate, both ends included.
struct ActionRange {
  std::string action;  // "walk", "pick up", ... (the header's name without its number)
  std::int64_t first = 0;
  std::int64_t last = 0;
};

// Frames [first, last] at `fps` (0-based) covered by the 1-based 24 fps frames [a, b]: frame k
// lies at k / fps seconds, and 24 fps frame f covers [(f - 1) / 24, f / 24).
ActionRange convert_24fps_range(std::int64_t a, std::int64_t b, double fps);

// action-annotations-24fps.csv: take -> its labelled ranges at `fps`. Cells hold "a - b" ranges
// separated by commas; anything else is an error naming file and line.
Result<std::map<std::string, std::vector<ActionRange>>> read_action_annotations(
    const std::string& path, double fps = 30);

// descriptions.csv: take -> a category from its trial description: the text before the first
// comma, lowercased, without a "scene - " prefix ("playground - climb, hang" -> "climb").
Result<std::map<std::string, std::string>> read_description_categories(const std::string& path);
std::string description_category(std::string_view long_label);

// A 61-frame motion window of a held-out clip: frames [centre - context, centre + context].
struct Window {
  int clip = 0;
  std::int64_t centre = 0;          // frame in the pose set
  std::int64_t local_centre = 0;    // frame in its clip
  std::vector<std::string> labels;  // actions covering the centre, else the description category
};

// `count` windows spread evenly over every centre whose whole window lies in its clip.
std::vector<Window> choose_windows(const PoseSet& set, int count, int context);

// Fills each window's labels: the actions whose ranges cover its centre frame; where none does,
// the take's description category; where the take has neither, none (never relevant).
void label_windows(const PoseSet& set,
                   const std::map<std::string, std::vector<ActionRange>>& actions,
                   const std::map<std::string, std::string>& descriptions,
                   std::vector<Window>& windows);

// Spearman's rank correlation (average ranks for ties) of two equally long samples.
double spearman(const std::vector<double>& a, const std::vector<double>& b);

// The entries above the diagonal of an n x n row-major matrix.
std::vector<double> upper_triangle(const std::vector<double>& matrix, int n);

// ELS: ||z_a - z_b|| of the windows' centre codes (codes: frames x code_dim of the whole set).
std::vector<double> els_matrix(const std::vector<float>& codes, int code_dim,
                               const std::vector<Window>& windows);

// DTW (per-frame Euclidean cost, unconstrained) between all windows, over `threads`.
Result<std::vector<double>> dtw_matrix(const PoseSet& set, const std::vector<Window>& windows,
                                       int context, int threads);

// Average interpolated precision of KNN ranking at recall levels. Every window with at least
// one relevant candidate is a query; candidates are the other windows, without those of the
// query's own clip unless same_clip; relevant candidates share a label with the query. The
// precision at recall r is the best precision at any rank whose recall reaches r.
struct RecallPrecision {
  std::vector<double> recall;
  std::vector<double> precision;
  double mean_average_precision = 0;
  int queries = 0;
};
RecallPrecision recall_precision(const std::vector<double>& distances,
                                 const std::vector<Window>& windows, bool same_clip,
                                 const std::vector<double>& levels);

// The code of one window's centre frame as a client would get it (the window alone encoded).
Result<std::vector<float>> encode_window(const encoder::EncoderModel<float>& model,
                                         const PoseSet& set, const Window& window, int context);

}  // namespace posetree::encoder_eval
