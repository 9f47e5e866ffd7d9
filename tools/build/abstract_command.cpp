#include "abstract_command.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "builder_ranks.h"
#include "posetree/abstraction/affinity_propagation.h"
#include "posetree/abstraction/pose_similarity.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/atomic_file.h"
#include "posetree/core/npy.h"
#include "posetree/core/pose_set.h"
#include "posetree/core/process_stats.h"
#include "posetree/core/skeleton16.h"
#include "shards_summary.h"

namespace posetree {
namespace {

struct AbstractArgs {
  std::string poses;
  std::string labels;
  std::string exemplars;
  double delta = 0.2;
  double preference = NAN;
  double damping = 0.5;
  int max_iter = 200;
  int convergence_iter = 15;
  int threads = 2;
  bool dense = false;
  int sparse = 0;  // k of the nearest-neighbour graph; 0: dense when it fits
  bool float_messages = false;
  bool json = false;
  std::string clips;       // sparse over ranks: rank boundaries at these clips' first frames
  std::string checkpoint;  // sparse: R and A saved here, and resumed from
  int checkpoint_every = 10;
};

double gib(std::uint64_t bytes) {
  return static_cast<double>(bytes) / (1024.0 * 1024 * 1024);
}

std::uint64_t physical_memory_bytes() {
  return static_cast<std::uint64_t>(sysconf(_SC_PHYS_PAGES)) *
         static_cast<std::uint64_t>(sysconf(_SC_PAGE_SIZE));
}

// The neighbours per pose when sparse AP is chosen for the user.
constexpr int kDefaultSparseK = 64;

// How AP will run: dense (double messages, else float) where it fits in 90 % of RAM, else sparse.
struct Method {
  int sparse_k = 0;  // 0: dense
  ApMessages messages = ApMessages::kDouble;
};

Result<Method> choose_method(std::int64_t n, const AbstractArgs& a) {
  if (a.sparse > 0) return Method{a.sparse, ApMessages::kDouble};
  if (builder_ranks().ranks() > 1 && a.dense)
    return Error{"--dense runs on one process; over " + std::to_string(builder_ranks().ranks()) +
                 " ranks use --sparse K"};
  if (builder_ranks().ranks() > 1)
    return Error{"over " + std::to_string(builder_ranks().ranks()) +
                 " ranks AP runs sparse: give --sparse K (and the same K to a one-process run "
                 "for the same labels)"};
  const std::uint64_t room = physical_memory_bytes() / 10 * 9;
  const ApMessages messages = a.float_messages ? ApMessages::kFloat : ApMessages::kDouble;
  // Double messages keep S alone (implicit responsibilities); float ones keep R and A as well.
  const std::uint64_t bytes =
      dense_ap_bytes(n, messages, ApResponsibilities::kImplicit, a.max_iter);
  if (bytes <= room) return Method{0, messages};
  if (!a.dense) {
    std::fprintf(stderr, "note: dense AP would need %.1f GiB; using sparse AP, k = %d\n",
                 gib(bytes), kDefaultSparseK);
    return Method{kDefaultSparseK, ApMessages::kDouble};
  }
  char text[200];
  std::snprintf(text, sizeof text,
                "dense AP on n = %lld poses needs %.1f GiB; this machine has %.1f",
                static_cast<long long>(n), gib(bytes), gib(physical_memory_bytes()));
  return Error{text};
}

Result<NpyArray<float>> read_poses(const std::string& path) {
  Result<NpyArray<float>> poses = read_npy_f32(path);
  if (!poses) return poses;
  const std::vector<std::int64_t>& shape = poses.value().shape;
  if (shape.size() != 3 || shape[1] != kJointCount || shape[2] != 3) {
    std::string got;
    for (std::int64_t d : shape) got += (got.empty() ? "" : " x ") + std::to_string(d);
    return Error{path + ": shape is (" + got + "), expected N x 16 x 3 poses"};
  }
  return poses;
}

nlohmann::json summary_json(const ApResult& r, const AbstractArgs& a, std::int64_t n,
                            const Method& m, double seconds) {
  return {{"n", n},
          {"k", r.exemplars.size()},
          {"iterations", r.iterations},
          {"converged", r.converged},
          {"preference", r.preference},
          {"delta", std::isnan(a.preference) ? nlohmann::json(a.delta) : nlohmann::json()},
          {"damping", a.damping},
          {"convergence_iter", a.convergence_iter},
          {"max_iter", a.max_iter},
          {"method", m.sparse_k > 0 ? "sparse" : "dense"},
          {"neighbours", m.sparse_k > 0 ? nlohmann::json(m.sparse_k) : nlohmann::json()},
          {"messages", m.messages == ApMessages::kDouble ? "double" : "float"},
          {"threads", a.threads},
          {"seconds", seconds},
          {"peak_rss_mib", peak_rss_mib()},
          {"labels", a.labels},
          {"exemplars", a.exemplars}};
}

// A fault for the checkpoint test: POSETREE_TEST_KILL_RANK_AT="R:I" makes rank R kill itself
// (SIGKILL, as a lost node) after iteration I.
void kill_rank_if_asked(int iteration) {
  static const char* spec = std::getenv("POSETREE_TEST_KILL_RANK_AT");
  int rank = -1, at = -1;
  if (spec && std::sscanf(spec, "%d:%d", &rank, &at) == 2 && rank == builder_ranks().rank() &&
      iteration == at)
    ::raise(SIGKILL);
}

// Labels and exemplars are replaced as one pair (write_files_atomically): a failed run leaves
// both earlier files as they were, never a new labels.npy beside an old exemplars.npy.
Status write_outputs(const ApResult& r, const AbstractArgs& a) {
  const auto n = static_cast<std::int64_t>(r.labels.size());
  const auto k = static_cast<std::int64_t>(r.exemplars.size());
  const std::string labels = encode_npy_i64({n}, r.labels.data());
  const std::string exemplars = encode_npy_i64({k}, r.exemplars.data());
  std::vector<std::pair<std::string, std::string_view>> files;
  if (!a.labels.empty()) files.emplace_back(a.labels, labels);
  if (!a.exemplars.empty()) files.emplace_back(a.exemplars, exemplars);
  return write_files_atomically(files);
}

int fail(const std::string& message) {
  if (builder_ranks().ranks() > 1)
    std::fprintf(stderr, "error (rank %d): %s\n", builder_ranks().rank(), message.c_str());
  else
    std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

int run_abstract(const AbstractArgs& a) {
  const Stopwatch clock;
  ApOptions options;
  options.delta = a.delta;
  if (!std::isnan(a.preference)) options.preference = a.preference;
  options.damping = a.damping;
  options.max_iter = a.max_iter;
  options.convergence_iter = a.convergence_iter;
  options.threads = a.threads;
  options.exchange = &builder_ranks();
  options.checkpoint_dir = a.checkpoint;
  options.checkpoint_every = a.checkpoint_every;
  const bool lead = is_lead_rank();
  if (Status ok = validate_ap_options(options); !ok) return fail(ok.error().message);
  if (!a.labels.empty() && a.labels == a.exemplars) {
    return fail("--labels and --exemplars name the same file: " + a.labels);
  }
  Result<NpyArray<float>> poses = read_poses(a.poses);
  if (!poses) return fail(poses.error().message);
  const std::int64_t n = poses.value().shape[0];
  if (!a.clips.empty()) {
    Result<std::vector<ClipRecord>> clips = read_clips_csv(a.clips);
    if (!clips) return fail(clips.error().message);
    for (const ClipRecord& c : clips.value()) {
      if (c.first_frame < 0 || c.first_frame >= n)
        return fail(a.clips + ": clip " + c.name + " starts at frame " +
                    std::to_string(c.first_frame) + ", outside the " + std::to_string(n) +
                    " poses");
      options.clip_starts.push_back(c.first_frame);
    }
    std::sort(options.clip_starts.begin(), options.clip_starts.end());
  }
  Result<Method> method = choose_method(n, a);
  if (!method) return fail(method.error().message);
  const Method& m = method.value();
  options.messages = m.messages;
  if (m.sparse_k > 0) {
    if (lead)
      std::fprintf(stderr, "sparse AP on %lld poses, %d nearest neighbours each, %d rank(s)\n",
                   static_cast<long long>(n), m.sparse_k, builder_ranks().ranks());
  } else {
    std::fprintf(stderr, "dense AP on %lld poses (%.2f GiB, %s messages)\n",
                 static_cast<long long>(n),
                 gib(dense_ap_bytes(n, m.messages, ApResponsibilities::kImplicit, a.max_iter)),
                 m.messages == ApMessages::kDouble ? "double" : "float");
  }
  options.stage = [lead](const std::string& line) {
    if (lead) std::fprintf(stderr, "%s\n", line.c_str());
  };
  options.progress = [lead](const ApProgress& p) {
    kill_rank_if_asked(p.iteration);
    if (lead && p.iteration % 10 == 0) {
      std::fprintf(stderr, "iteration %d: %lld exemplars, %lld changes\n", p.iteration,
                   static_cast<long long>(p.exemplars), static_cast<long long>(p.changes));
    }
  };
  const float* data = poses.value().data.data();
  MedianEstimate median;
  Result<ApResult> result =
      m.sparse_k > 0 ? abstract_poses_sparse(data, n, m.sparse_k, options, a.poses, &median)
                     : abstract_poses(data, n, options, a.poses);
  if (!result) return fail(result.error().message);
  const ApResult& r = result.value();
  if (r.exemplars.empty()) {
    return fail("AP found no exemplars in " + std::to_string(r.iterations) +
                " iterations; try a larger --max-iter or --damping");
  }
  const nlohmann::json shards = shards_json(r.shards, clock.seconds());
  if (!lead) return 0;
  if (Status ok = write_outputs(r, a); !ok) return fail(ok.error().message);
  if (m.sparse_k > 0 && std::isnan(a.preference) && !median.exact) {
    std::fprintf(stderr,
                 "note: the median similarity %.6f is that of %lld sampled pairs (99.9 %% interval "
                 "for all pairs: %.6f to %.6f)\n",
                 median.median, static_cast<long long>(median.pairs), median.low, median.high);
  }
  if (!r.converged) {
    std::fprintf(stderr, "warning: AP did not converge in %d iterations\n", r.iterations);
  }
  if (a.json) {
    nlohmann::json j = summary_json(r, a, n, m, clock.seconds());
    if (m.sparse_k > 0) j.update(shards);
    if (m.sparse_k > 0 && std::isnan(a.preference)) {
      j["median"] = {{"value", median.median},
                     {"exact", median.exact},
                     {"pairs", median.pairs},
                     {"low", median.low},
                     {"high", median.high}};
    }
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("abstracted %lld poses into %zu exemplars: %d iterations (%s), %.2f s, %.0f MiB\n",
                static_cast<long long>(n), r.exemplars.size(), r.iterations,
                r.converged ? "converged" : "not converged", clock.seconds(), peak_rss_mib());
  }
  return 0;
}

}  // namespace

void add_abstract_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<AbstractArgs>();
  CLI::App* cmd = app.add_subcommand(
      "abstract", "Cluster poses by Affinity Propagation; write every frame's exemplar frame");
  cmd->add_option("--poses", args->poses, "Poses (N x 16 x 3 float32 .npy)")->required();
  cmd->add_option("--labels", args->labels, "Write, per frame, its exemplar's frame (int64 .npy)");
  cmd->add_option("--exemplars", args->exemplars, "Write the sorted exemplar frames (int64 .npy)");
  CLI::Option* delta = cmd->add_option("--delta", args->delta,
                                       "Preference = delta x median similarity (default 0.2)");
  cmd->add_option("--preference", args->preference, "An absolute preference instead of --delta")
      ->excludes(delta);
  cmd->add_option("--damping", args->damping, "Damping, in [0.5, 1)")->capture_default_str();
  cmd->add_option("--max-iter", args->max_iter, "Most iterations")->capture_default_str();
  cmd->add_option("--convergence-iter", args->convergence_iter,
                  "Stop when the exemplars stay the same this many iterations")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads")->capture_default_str();
  CLI::Option* dense =
      cmd->add_flag("--dense", args->dense, "Dense AP even where sparse would be chosen");
  cmd->add_option("--sparse", args->sparse, "Sparse AP on a graph of each pose's K nearest poses")
      ->check(CLI::Range(1, 100000))
      ->excludes(dense);
  cmd->add_flag("--float-messages", args->float_messages,
                "float32 R and A matrices (12 bytes a pair, the default keeps 4); may differ from "
                "scikit-learn");
  cmd->add_option("--clips", args->clips,
                  "Sparse over several ranks: the clip table (clips.csv), so that each rank "
                  "holds whole clips");
  cmd->add_option("--checkpoint", args->checkpoint,
                  "Sparse: save R and A in this folder every --checkpoint-every iterations, and "
                  "resume from a matching checkpoint there");
  cmd->add_option("--checkpoint-every", args->checkpoint_every, "Iterations between checkpoints")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the summary as JSON (with ranks and edge_share)");
  cmd->callback([args, &exit_code]() { exit_code = run_abstract(*args); });
}

}  // namespace posetree
