#include "eval_encoder_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "encoder_eval_report.h"
#include "posetree/core/process_stats.h"
#include "posetree/encoder/codes.h"
#include "posetree/encoder/dtw.h"
#include "posetree/encoder/model_file.h"
#include "posetree/encoder/presets.h"
#include "posetree/encoder/trainer.h"
#include "posetree/eval/encoder_eval.h"
#include "rig_noise_options.h"  // the options posetree-build train takes too

namespace posetree {
namespace {

using encoder_eval::Window;

struct EvalEncoderArgs {
  std::string cmu = "../shared/data/cmu";
  int every = 5;
  int windows = 737;
  std::string preset = "default";
  std::optional<int> epochs;
  long long budget_segments = 0;
  std::optional<int> hidden;
  double beta = 1.0;
  std::uint64_t seed = 1;
  int threads = 2;
  std::string model, model_beta0;
  std::string save_model, save_model_beta0;
  std::string training_poses, training_clips;
  bool same_clip = false;
  std::string train_rig = "all", eval_rig = "all";
  std::string train_as, eval_as;           // the same takes read from this rig's files
  std::int64_t train_frames = 0;           // > 0: an evenly spread subset of the training takes
  std::vector<std::string> train_exclude;  // name prefixes of training takes left out
  std::string normalize = "directions";
  encoder::RigAugmentation augmentation;
  int timing_queries = 3;
  bool json = false;
};

struct ModelInfo {
  encoder::EncoderModel<float> model;
  nlohmann::json info;
};

Result<ModelInfo> obtain_model(const EvalEncoderArgs& a, const PoseSet& train, double beta,
                               const std::string& path, const std::string& save) {
  ModelInfo m;
  if (!path.empty()) {
    Result<encoder::EncoderModel<float>> read = encoder::read_model(path);
    if (!read) return read.error();
    m.model = std::move(read.value());
    m.info = {{"source", path}, {"hidden", m.model.config.hidden}};
    return m;
  }
  encoder::TrainOptions o = encoder_preset(a.preset);
  if (a.epochs) o.epochs = *a.epochs;
  if (a.hidden) o.config.hidden = *a.hidden;
  o.beta = beta;
  o.seed = a.seed;
  o.threads = a.threads;
  o.augmentation = a.augmentation;
  apply_training_budget(clip_spans(train.clips), a.preset, a.budget_segments, a.epochs.has_value(),
                        o);
  std::fprintf(stderr,
               "training (beta %g): %lld frames of %zu takes, hidden %d, %d epochs, %lld budget "
               "segments\n",
               beta, static_cast<long long>(train.frame_count()), train.clips.size(),
               o.config.hidden, o.epochs, static_cast<long long>(o.budget_segments));
  const Stopwatch clock;
  Result<encoder::EncoderModel<float>> trained = encoder::train_encoder(
      train.poses.data(), train.frame_count(), clip_spans(train.clips), o,
      [beta](const encoder::EpochReport& r) {
        std::fprintf(stderr, "  beta %g epoch %d/%d: loss %.5f (reconstruction %.5f), %.1f s\n",
                     beta, r.epoch, r.epochs, r.loss, r.reconstruction, r.seconds);
      });
  if (!trained) return trained.error();
  m.model = std::move(trained.value());
  m.info = {{"source", "trained"},
            {"preset", a.preset},
            {"hidden", o.config.hidden},
            {"epochs", o.epochs},
            {"budget_segments", o.budget_segments},
            {"beta", beta},
            {"seed", o.seed},
            {"threads", o.threads},
            {"augment_rest_degrees", o.augmentation.rest_degrees},
            {"augment_bone_length", o.augmentation.bone_length},
            {"train_seconds", clock.seconds()}};
  if (!save.empty()) {
    Status written = encoder::write_model(save, m.model);
    if (!written) return written.error();
    m.info["saved"] = save;
  }
  return m;
}

// Ranks query windows against the others by DTW (one thread, as the seed's fastDTW timing) and by
// ELS: the query window encoded alone plus distances to the others' stored codes, then a sort.
Result<RankingTiming> time_ranking(const EvalEncoderArgs& a,
                                   const encoder::EncoderModel<float>& model, const PoseSet& set,
                                   const std::vector<float>& codes,
                                   const std::vector<Window>& windows) {
  const int context = model.config.context;
  const int frames = 2 * context + 1;
  const int c = model.config.code_dim;
  const int n = static_cast<int>(windows.size());
  RankingTiming t;
  t.others = n - 1;
  std::vector<std::pair<double, int>> order;
  for (int k = 0; k < a.timing_queries && k < n; ++k) {
    const int q = static_cast<int>(static_cast<long long>(k) * n / a.timing_queries);
    const encoder::PoseWindow query{set.poses.data() + (windows[q].centre - context) * kPoseFloats,
                                    frames};
    Stopwatch dtw_clock;
    order.clear();
    for (int j = 0; j < n; ++j) {
      if (j == q) continue;
      const encoder::PoseWindow other{
          set.poses.data() + (windows[j].centre - context) * kPoseFloats, frames};
      order.push_back({encoder::dtw_distance(query, other, kPoseFloats), j});
    }
    std::sort(order.begin(), order.end());
    t.dtw += dtw_clock.seconds();

    Stopwatch els_clock;
    Result<std::vector<float>> z = encoder_eval::encode_window(model, set, windows[q], context);
    if (!z) return z.error();
    Stopwatch index_clock;
    order.clear();
    for (int j = 0; j < n; ++j) {
      if (j == q) continue;
      const float* b = codes.data() + windows[j].centre * c;
      double s = 0;
      for (int i = 0; i < c; ++i) s += (z.value()[i] - b[i]) * (z.value()[i] - b[i]);
      order.push_back({std::sqrt(s), j});
    }
    std::sort(order.begin(), order.end());
    t.els_index += index_clock.seconds();
    t.els += els_clock.seconds();
    ++t.queries;
  }
  if (t.queries > 0) {
    t.dtw /= t.queries;
    t.els /= t.queries;
    t.els_index /= t.queries;
  }
  return t;
}

// "daz": the takes read from the Daz BVH files; "asf+daz": from the ASF/AMC files, only the
// takes the Daz BVH folder also has (the same takes in both rigs).
std::vector<encoder_eval::Take> takes_as(const std::vector<encoder_eval::Take>& takes,
                                         const std::string& cmu, const std::string& spec) {
  const std::size_t plus = spec.find('+');
  if (plus == std::string::npos) return encoder_eval::takes_in_rig(takes, cmu, spec);
  return encoder_eval::takes_in_rig(encoder_eval::takes_in_rig(takes, cmu, spec.substr(plus + 1)),
                                    cmu, spec.substr(0, plus));
}

int fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

std::vector<std::string> names_of(const std::vector<encoder_eval::Take>& takes) {
  std::vector<std::string> out;
  for (const encoder_eval::Take& t : takes) out.push_back(t.name);
  return out;
}

int run(const EvalEncoderArgs& a) {
  const Stopwatch clock;
  Result<std::vector<encoder_eval::Take>> takes = encoder_eval::distinct_takes(a.cmu);
  if (!takes) return fail(takes.error().message);
  encoder_eval::TakeSplit split = encoder_eval::split_takes(takes.value(), a.every);
  // Across rigs: train on one rig's takes and evaluate on another's (the split keeps them apart).
  split.train = encoder_eval::takes_of_rig(split.train, a.train_rig);
  split.held_out = encoder_eval::takes_of_rig(split.held_out, a.eval_rig);
  if (!a.train_as.empty()) split.train = takes_as(split.train, a.cmu, a.train_as);
  split.train = encoder_eval::takes_without_prefixes(split.train, a.train_exclude);
  if (!a.eval_as.empty()) split.held_out = takes_as(split.held_out, a.cmu, a.eval_as);
  if (split.held_out.empty() || split.train.empty()) {
    return fail("--hold-out-every " + std::to_string(a.every) +
                " with the rig and --train-exclude options leaves no held-out or no training "
                "takes among " +
                std::to_string(takes.value().size()));
  }
  Result<std::map<std::string, std::vector<encoder_eval::ActionRange>>> actions =
      encoder_eval::read_action_annotations(a.cmu + "/action-annotations-24fps.csv");
  if (!actions) return fail(actions.error().message);
  Result<std::map<std::string, std::string>> descriptions =
      encoder_eval::read_description_categories(a.cmu + "/descriptions.csv");
  if (!descriptions) return fail(descriptions.error().message);

  std::fprintf(stderr, "importing %zu training and %zu held-out takes (%s)\n", split.train.size(),
               split.held_out.size(), a.normalize.c_str());
  Result<PoseSet> train = encoder_eval::import_takes(split.train, 30, a.normalize);
  if (!train) return fail(train.error().message);
  if (a.train_frames > 0) {
    train = encoder_eval::spread_subset(train.value(), a.train_frames);
    std::vector<encoder_eval::Take> kept;
    for (const ClipRecord& c : train.value().clips) {
      for (const encoder_eval::Take& t : split.train) {
        if (t.name == c.name) kept.push_back(t);
      }
    }
    split.train = kept;
    std::fprintf(stderr, "training subset: %zu takes, %lld frames\n", train.value().clips.size(),
                 static_cast<long long>(train.value().frame_count()));
  }
  Result<PoseSet> held = encoder_eval::import_takes(split.held_out, 30, a.normalize);
  if (!held) return fail(held.error().message);
  if (!a.training_poses.empty() || !a.training_clips.empty()) {
    Status w = write_pose_set(train.value(), a.training_poses, a.training_clips);
    if (!w) return fail(w.error().message);
  }

  Result<ModelInfo> els = obtain_model(a, train.value(), a.beta, a.model, a.save_model);
  if (!els) return fail(els.error().message);
  Result<ModelInfo> beta0 = obtain_model(a, train.value(), 0.0, a.model_beta0, a.save_model_beta0);
  if (!beta0) return fail(beta0.error().message);
  const int context = els.value().model.config.context;
  if (beta0.value().model.config.context != context) {
    return fail("the two models reconstruct windows of different lengths");
  }

  std::vector<Window> windows = encoder_eval::choose_windows(held.value(), a.windows, context);
  if (windows.size() < 3) return fail("fewer than 3 windows fit in the held-out takes");
  encoder_eval::label_windows(held.value(), actions.value(), descriptions.value(), windows);
  std::map<std::string, int> label_counts;
  for (const Window& w : windows) {
    label_counts[w.labels.empty() ? "(none)" : w.labels.front()] += 1;
  }
  const int n = static_cast<int>(windows.size());

  std::fprintf(stderr, "encoding the held-out takes; DTW over %d windows\n", n);
  const std::vector<encoder::ClipSpan> spans = clip_spans(held.value().clips);
  Result<std::vector<float>> codes =
      encoder::encode_frames(els.value().model, held.value().poses.data(),
                             held.value().frame_count(), kPoseFloats, spans, a.threads);
  if (!codes) return fail(codes.error().message);
  Result<std::vector<float>> codes0 =
      encoder::encode_frames(beta0.value().model, held.value().poses.data(),
                             held.value().frame_count(), kPoseFloats, spans, a.threads);
  if (!codes0) return fail(codes0.error().message);
  const Stopwatch dtw_clock;
  Result<std::vector<double>> dtw =
      encoder_eval::dtw_matrix(held.value(), windows, context, a.threads);
  if (!dtw) return fail(dtw.error().message);
  const double dtw_matrix_seconds = dtw_clock.seconds();
  const std::vector<double> d_els =
      encoder_eval::els_matrix(codes.value(), els.value().model.config.code_dim, windows);
  const std::vector<double> d_els0 =
      encoder_eval::els_matrix(codes0.value(), beta0.value().model.config.code_dim, windows);

  const std::vector<double> u_dtw = encoder_eval::upper_triangle(dtw.value(), n);
  const double rho = encoder_eval::spearman(encoder_eval::upper_triangle(d_els, n), u_dtw);
  const double rho0 = encoder_eval::spearman(encoder_eval::upper_triangle(d_els0, n), u_dtw);

  std::vector<double> levels;
  for (int k = 1; k <= 20; ++k) levels.push_back(k * 0.05);
  const encoder_eval::RecallPrecision rp_dtw =
      encoder_eval::recall_precision(dtw.value(), windows, a.same_clip, levels);
  const encoder_eval::RecallPrecision rp_els =
      encoder_eval::recall_precision(d_els, windows, a.same_clip, levels);
  const encoder_eval::RecallPrecision rp_els0 =
      encoder_eval::recall_precision(d_els0, windows, a.same_clip, levels);

  Result<RankingTiming> timing =
      time_ranking(a, els.value().model, held.value(), codes.value(), windows);
  if (!timing) return fail(timing.error().message);

  EncoderEvalReport r;
  r.every = a.every;
  r.train_rig = a.train_rig;
  r.eval_rig = a.eval_rig;
  r.normalize = a.normalize;
  r.train_as = a.train_as;
  r.eval_as = a.eval_as;
  r.train_takes = names_of(split.train);
  r.held_out_takes = names_of(split.held_out);
  r.train_frames = train.value().frame_count();
  r.held_out_frames = held.value().frame_count();
  r.windows = n;
  r.context = context;
  r.label_counts = label_counts;
  r.els_model = els.value().info;
  r.beta0_model = beta0.value().info;
  r.spearman = rho;
  r.spearman_beta0 = rho0;
  r.pairs = u_dtw.size();
  r.same_clip = a.same_clip;
  r.recall_levels = levels;
  r.dtw = rp_dtw;
  r.els = rp_els;
  r.els_beta0 = rp_els0;
  r.timing = timing.value();
  r.dtw_matrix_seconds = dtw_matrix_seconds;
  r.seconds = clock.seconds();
  r.peak_rss_mib = peak_rss_mib();
  if (a.json) {
    std::cout << report_json(r).dump(2) << "\n";
  } else {
    print_report(r);
  }
  return 0;
}

}  // namespace

void add_eval_encoder_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<EvalEncoderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "encoder", "ELS vs DTW on held-out CMU takes: Spearman, recall-precision, ranking time");
  cmd->add_option("--cmu", args->cmu, "CMU folder (asf-amc, bvh-daz, bvh-mb, the two CSVs)")
      ->capture_default_str();
  cmd->add_option("--hold-out-every", args->every, "Hold out every Nth distinct take")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  cmd->add_option("--windows", args->windows, "Motion windows drawn from the held-out takes")
      ->check(CLI::Range(3, 20000))
      ->capture_default_str();
  cmd->add_option("--preset", args->preset, "Training preset (quick or default)")
      ->check(CLI::IsMember({"quick", "default"}))
      ->capture_default_str();
  cmd->add_option("--budget-segments", args->budget_segments,
                  "Segment-steps drawn across the training takes instead of epochs")
      ->check(CLI::Range(1LL, 1LL << 40));
  cmd->add_option("--epochs", args->epochs, "Training epochs (preset: 60 quick, 200)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--hidden", args->hidden, "LSTM units per direction (preset: 64 quick, 128)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--beta", args->beta, "Smoothness weight of the ELS model")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Training seed")->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--model", args->model,
                  "Use this model (trained on the training split) instead of training one");
  cmd->add_option("--model-beta0", args->model_beta0, "Use this beta = 0 model likewise");
  cmd->add_option("--save-model", args->save_model, "Write the trained ELS model here");
  cmd->add_option("--save-model-beta0", args->save_model_beta0,
                  "Write the trained beta = 0 model here");
  cmd->add_option("--training-poses", args->training_poses,
                  "Write the training split's poses (.npy) for posetree-build train");
  cmd->add_option("--training-clips", args->training_clips,
                  "Write the training split's clip table (.csv)");
  const std::vector<std::string> rigs = {"all", "asf", "daz", "mb"};
  cmd->add_option("--train-rig", args->train_rig,
                  "Train only on the training takes of this rig: all, asf, daz, mb")
      ->check(CLI::IsMember(rigs))
      ->capture_default_str();
  cmd->add_option("--eval-rig", args->eval_rig,
                  "Evaluate only on the held-out takes of this rig: all, asf, daz, mb")
      ->check(CLI::IsMember(rigs))
      ->capture_default_str();
  cmd->add_option("--train-frames", args->train_frames,
                  "Train on takes spread evenly over the training split, about this many frames "
                  "(to compare rigs at one data size)")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40));
  cmd->add_option("--train-exclude", args->train_exclude,
                  "Leave out the training takes whose name starts with this (01_: CMU subject 1; "
                  "repeatable), to change the content while the rig stays");
  cmd->add_option("--normalize", args->normalize,
                  "Import normalization: retarget, rest or directions (README, Rest pose)")
      ->check(CLI::IsMember({"retarget", "rest", "directions"}))
      ->capture_default_str();
  add_rig_noise_options(cmd, args->augmentation);
  const std::vector<std::string> recorded = {"asf",     "daz",    "mb",    "asf+daz",
                                             "daz+asf", "asf+mb", "mb+asf"};
  cmd->add_option("--train-as", args->train_as,
                  "Read the training takes from this rig's files where it has them (asf, daz, "
                  "mb; asf+daz: from ASF/AMC, only takes the Daz folder has too), leaving out "
                  "the others: the same takes in another rig")
      ->check(CLI::IsMember(recorded));
  cmd->add_option("--eval-as", args->eval_as,
                  "Read the held-out takes from this rig's files likewise")
      ->check(CLI::IsMember(recorded));
  cmd->add_flag("--same-clip", args->same_clip,
                "Rank windows of the query's own take too (default: only other takes)");
  cmd->add_option("--timing-queries", args->timing_queries, "Queries timed for the ranking")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the results as JSON");
  cmd->callback([args, &exit_code]() { exit_code = run(*args); });
}

}  // namespace posetree
