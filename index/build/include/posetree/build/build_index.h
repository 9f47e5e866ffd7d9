// The whole offline job as one call: motion files -> import -> abstraction -> tree -> encoder ->
// one verified .ptree file, with a stage cache beside it (ozz's tools-as-a-library).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/rank_exchange.h"
#include "posetree/build/code_lists_builder.h"
#include "posetree/core/result.h"
#include "posetree/encoder/rig_augmentation.h"
#include "posetree/import/motion_importer.h"

namespace posetree {

// The version written into every index's metadata (CMake's project version).
const char* posetree_version();

struct BuildOptions {
  std::string out;  // the index file to write (atomically)
  // Instead of motion files: an import's poses.npy (N x 16 x 3) and clips.csv, used as they are.
  std::string poses, clips;
  std::string model;               // a trained encoder to use instead of training one
  std::string clip_tags;           // CSV of each clip's tags (clip_tags_file.h); empty: none
  bool mirror = false;             // add each clip's left/right mirror to the library
  std::string cache;               // stage cache folder; empty: OUT.cache
  std::string preset = "default";  // "quick" (sample, tests) or "default"
  double fps = 30;
  double delta = 0.2;           // AP preference factor
  std::size_t skip_frames = 0;  // leading frames dropped from each clip
  bool skip_bad = false;        // index the other files when one is bad
  Normalization normalization = Normalization::kDirections;  // or through the rest pose
  RestPose rest = RestPose::kBind;                           // retargeting's rest pose
  bool dense = false;   // dense AP even above the automatic limit (if memory allows)
  int sparse = 0;       // K of sparse AP's nearest-neighbour graph; 0: chosen by the pose count
  int neighbours = 30;  // quartet neighbours K
  int epochs = 0;       // encoder epochs; 0: the preset's
  long long budget_segments = 0;  // encoder segment-steps; 0: epochs, capped by the preset
  // Rig noise while the encoder trains (off by default; README "Codes across rigs"): for a
  // library of several rigs, or one that live performers of other rigs will query.
  encoder::RigAugmentation augmentation;
  int hidden = 0;       // encoder LSTM units; 0: the preset's
  double ratio = 1.2;   // quartet reliability ratio R
  double decay = 0.95;  // quartet rank decay
  long long max_quartets = 4'000'000;
  unsigned long long seed = 1;  // of every stage
  // More exemplars than this get levels above them (the hierarchy), so that the top tree holds
  // at most this many leaves; 0: one level always (at most 65536 exemplars).
  std::int64_t max_leaves = 2000;
  // Refuse more exemplars than this as soon as AP ends (the index's own limit, 65536, always
  // applies); 0: only that limit.
  std::int64_t max_exemplars = 0;
  CodeListOptions code_lists;  // KNN's inverted file, made above code_lists.min_frames frames
  // Progress lines (stage starts and ends, AP method, the tree stage's steps at most every 3 s,
  // encoder epochs, skipped files), each ending in a newline; empty: silent.
  std::function<void(const std::string&)> progress;
  // Several ranks (MPI) building one index together: sparse AP and the codes split by clips,
  // the tree, the encoder's training and the file on rank 0; the file is byte for byte the one
  // process's. Null: this process alone.
  RankExchange* exchange = nullptr;
};

// One stage's wall time and peak resident memory.
struct StageTiming {
  double seconds = 0;
  double peak_mib = 0;
};

struct BuildReport {
  std::string out;
  std::int64_t frames = 0;
  std::size_t clips = 0;
  std::size_t exemplars = 0;
  std::vector<std::size_t> levels;   // exemplars per level, level 0 first
  std::string ap;                    // "dense" or "sparse K=<k>"
  std::vector<SkippedFile> skipped;  // with skip_bad
  // import, abstraction, tree or hierarchy, encoder, codes, knn-lists, write
  std::map<std::string, StageTiming> stages;
  bool per_stage_peaks = true;  // false: a stage's peak is the process's so far (no /proc reset)
  std::map<std::string, std::string>
      cache;  // abstraction, tree, hierarchy: cached|computed; encoder: given|cached|trained
  double total_seconds = 0;
  double peak_mib = 0;  // the process's peak over all stages
  ApShards shards;      // how sparse AP split over ranks (one rank when not sharded)
  bool wrote = true;    // false on ranks other than 0, which leave the file to rank 0
};

// Runs every stage (reusing cached AP labels and encoders whose inputs and parameters are
// unchanged) and writes the index only once a reader has accepted its bytes.
Result<BuildReport> build_index(const std::vector<std::string>& inputs,
                                const BuildOptions& options);

}  // namespace posetree
