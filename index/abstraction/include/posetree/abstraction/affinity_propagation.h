// Affinity Propagation (Frey & Dueck 2007) over a dense similarity matrix, as scikit-learn runs it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

class RankExchange;

// One iteration's state, for progress reports on long runs.
struct ApProgress {
  int iteration = 0;           // 1-based
  std::int64_t exemplars = 0;  // points whose a(k,k) + r(k,k) > 0
  std::int64_t changes = 0;    // points whose exemplar status flipped this iteration
};

// The precision of the responsibility and availability matrices.
enum class ApMessages {
  kDouble,  // as scikit-learn: its labels exactly, on the same float32 similarities
  kFloat,   // 12 B a pair, for larger n; near-ties in the data may then resolve differently
};

// How double messages over float32 similarities keep the responsibilities; both give
// scikit-learn's labels bit for bit.
enum class ApResponsibilities {
  kImplicit,  // no R or A matrix: r = alpha * s + c(i) (the unrolled update) where it is
              // negative, and then a is one value per column; scikit-learn's exact r and a on a
              // short per-row list of columns elsewhere (ap_implicit_pass.h): S alone, 4 B a pair
              // (plus 24 B a point an iteration of history), a fifth of the memory traffic
  kStored,    // an n x n matrix updated as scikit-learn does (20 B a pair)
};

struct ApOptions {
  double delta = 0.2;                // preference = delta * median of the off-diagonal similarities
  std::optional<double> preference;  // an absolute preference instead of delta * median
  double damping = 0.5;              // in [0.5, 1), as scikit-learn
  int convergence_iter = 15;         // stop once the exemplars stay the same this many iterations
  int max_iter = 200;
  int threads = 2;
  ApMessages messages = ApMessages::kDouble;  // ignored for double similarities (always double)
  // Only for float32 similarities with double messages (double similarities always store R).
  ApResponsibilities responsibilities = ApResponsibilities::kImplicit;
  // Adds scikit-learn's tie-breaking noise, drawn as numpy's RandomState(noise_seed) does.
  bool sklearn_noise = true;
  std::uint32_t noise_seed = 0;
  std::function<void(const ApProgress&)> progress;  // called after every iteration when set
  // Called with one line after each stage of a long run before the iterations (sparse AP: the
  // median, the neighbour graph), when set.
  std::function<void(const std::string&)> stage;
  // Sparse AP: (rows done, n) while the neighbour graph is built, when set (calling thread).
  std::function<void(std::int64_t, std::int64_t)> graph_progress;
  // Sparse AP over several ranks (MPI, posetree_distributed), each holding a range of rows;
  // null: this process alone. The labels are the same bits for any number of ranks.
  RankExchange* exchange = nullptr;
  std::vector<std::int64_t> clip_starts;  // sparse: rank boundaries snap to these first frames
  // Sparse: R and A saved every checkpoint_every iterations into this folder (atomic, CRC-32);
  // a run that finds a matching checkpoint there resumes from it. Empty: none.
  std::string checkpoint_dir;
  int checkpoint_every = 10;
};

// How sharded sparse AP split the work (one entry per rank), and what it exchanged.
struct ApShards {
  int ranks = 1;
  std::vector<std::int64_t> rows, edges;  // per rank
  std::vector<std::int64_t> r_sent;       // per rank: responsibilities sent an iteration
  std::vector<std::int64_t> totals_sent;  // per rank: column totals sent an iteration
  std::int64_t graph_pairs_sent = 0;      // reverse kNN pairs sent while building the graph
  int resumed_from = 0;                   // iterations restored from a checkpoint (0: none)
};

// The clustering: every point's exemplar, itself a point.
struct ApResult {
  std::vector<std::int64_t> labels;     // per point, the index of its exemplar (-1 if none found)
  std::vector<std::int64_t> exemplars;  // sorted point indices
  int iterations = 0;
  bool converged = false;
  double preference = 0;  // the preference used
  ApShards shards;        // sparse AP: the split over ranks
};

// Checks the options; errors name the field ("damping must be in [0.5, 1), got 1").
Status validate_ap_options(const ApOptions& options);

// Bytes dense AP keeps over float32 similarities: S and, with stored R or float messages, the
// message matrices; with implicit responsibilities S and a few KiB a point (its history grows
// with max_iter).
std::uint64_t dense_ap_bytes(std::int64_t n, ApMessages messages,
                             ApResponsibilities responsibilities = ApResponsibilities::kImplicit,
                             int max_iter = 200);

// Whether dense AP over n poses fits in 80 % of this machine's memory.
bool dense_ap_fits(std::int64_t n);

// The automatic choice between the two: 0 (dense, scikit-learn's labels) up to 30,000 poses where
// it fits, else the K of sparse AP (64). Dense keeps S (4 B a pair): all 25,932 distinct CMU frames
// take about 16 s and 2.9 GB, and it grows as n^2; sparse stays at a few hundred MiB at any n
// (ARI 0.98 against dense on the CMU frames).
int automatic_sparse_k(std::int64_t n);

// Runs AP on a row-major n x n similarity matrix (consumed: its diagonal and noise go in place).
// With double messages the arithmetic is scikit-learn's, in its order, on a matrix of the same
// dtype, so the labels equal its labels bit for bit; float messages do its steps in float32 (the
// column totals summed in double, in another order). Results do not depend on thread count.
Result<ApResult> affinity_propagation(std::vector<float> similarity, std::int64_t n,
                                      const ApOptions& options);
Result<ApResult> affinity_propagation(std::vector<double> similarity, std::int64_t n,
                                      const ApOptions& options);

// Refuses an empty or non-finite pose array, naming `source`, the frame and the joint.
Status check_poses(const float* poses, std::int64_t n, const std::string& source);

// Clusters n poses (n x 48 floats): checks them, builds the float32 similarities, runs AP.
// Errors name `source` (the poses file) and the frame and joint at fault.
Result<ApResult> abstract_poses(const float* poses, std::int64_t n, const ApOptions& options,
                                const std::string& source = "poses");

}  // namespace posetree
