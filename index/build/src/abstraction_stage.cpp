#include "abstraction_stage.h"

#include <algorithm>
#include <cstdio>

#include "build_ranks.h"
#include "posetree/abstraction/sparse_affinity_propagation.h"
#include "posetree/core/npy.h"
#include "posetree/tree/tree_progress.h"
#include "stage_cache.h"

namespace posetree::build_detail {
namespace {

// AP over the poses, with progress where asked.
Result<ApResult> abstraction(const PoseSet& set, const BuildOptions& a, int sparse_k) {
  ApOptions options;
  options.delta = a.delta;
  options.exchange = a.exchange;
  options.clip_starts = clip_starts(set);
  const std::int64_t n = set.frame_count();
  // Progress: the sparse graph's rows, then AP's iterations (at most every 3 s), stage lines.
  TreeProgressPrinter printer([&a](const std::string& line) { say(a, "%s", line.c_str()); });
  if (a.progress) {
    options.stage = [&a](const std::string& line) { say(a, "  %s\n", line.c_str()); };
    options.graph_progress = [&printer](std::int64_t done, std::int64_t total) {
      printer({"ap: neighbour graph rows", done, total});
    };
    options.progress = [&printer, &options](const ApProgress& p) {
      printer({"ap: iterations (at most)", p.iteration, options.max_iter});
    };
  }
  if (sparse_k == 0) {
    say(a, "dense AP on %lld poses\n", static_cast<long long>(n));
    return abstract_poses(set.poses.data(), n, options, "poses");
  }
  say(a, "sparse AP on %lld poses over %d nearest poses each\n", static_cast<long long>(n),
      sparse_k);
  return abstract_poses_sparse(set.poses.data(), n, sparse_k, options, "poses");
}

}  // namespace

Result<int> ap_method(std::int64_t n, const BuildOptions& a) {
  if (a.sparse > 0) return a.sparse;
  if (ranks_of(a).ranks() > 1)
    return Error{"over " + std::to_string(ranks_of(a).ranks()) +
                 " ranks AP runs sparse: give --sparse K (64 is what one process chooses for "
                 "large libraries), and the same K to a one-process build for the same file"};
  if (a.dense) {
    if (dense_ap_fits(n)) return 0;
    char text[160];
    std::snprintf(text, sizeof text,
                  "--dense: dense AP on %lld poses needs %.1f GiB, more than 80 %% of this "
                  "machine's memory; use --sparse K",
                  static_cast<long long>(n),
                  static_cast<double>(dense_ap_bytes(n, ApMessages::kDouble)) / (1 << 30));
    return Error{text};
  }
  return automatic_sparse_k(n);
}

std::string ap_method_name(int sparse_k) {
  return sparse_k > 0 ? "sparse K=" + std::to_string(sparse_k) : "dense";
}

std::string normalization_key(const BuildOptions& a) {
  return "normalize=" + std::string(normalization_name(a.normalization)) +
         (a.normalization != Normalization::kDirections
              ? " rest=" + std::string(rest_pose_name(a.rest))
              : std::string());
}

Result<ApResult> abstraction_stage(const PoseSet& set, const BuildOptions& a, int sparse_k,
                                   const std::string& dir,
                                   std::map<std::string, std::string>& cache_log) {
  // The poses' bytes already differ between normalizations; the mode is named too, so that no
  // cached stage of one is ever read for the other.
  // Sparse labels made before its noise became a hash of each edge (for ranks) are not reused.
  const std::string noise = sparse_k > 0 ? " noise=edge-hash" : "";
  const std::string k = key("ap delta=" + std::to_string(a.delta) + " " + ap_method_name(sparse_k) +
                                noise + " " + normalization_key(a),
                            set.poses.data(), set.poses.size() * 4);
  const std::string path = dir + "/ap-" + k + ".npy";
  Result<NpyArray<std::int64_t>> hit = build_detail::cache_entry_intact(path)
                                           ? read_npy_i64(path)
                                           : Result<NpyArray<std::int64_t>>(Error{"not sealed"});
  // A cache file is trusted only if it is a valid labelling: in range, exemplars label themselves.
  const auto valid = [](const std::vector<std::int64_t>& labels) {
    const auto n = static_cast<std::int64_t>(labels.size());
    return std::all_of(labels.begin(), labels.end(),
                       [&](std::int64_t l) { return l >= 0 && l < n && labels[l] == l; });
  };
  const bool usable =
      hit && hit.value().data.size() == set.poses.size() / kPoseFloats && valid(hit.value().data);
  if (all_ok(ranks_of(a), usable)) {
    cache_log["abstraction"] = "cached";
    ApResult r;
    r.labels = hit.value().data;
    r.exemplars = r.labels;
    std::sort(r.exemplars.begin(), r.exemplars.end());
    r.exemplars.erase(std::unique(r.exemplars.begin(), r.exemplars.end()), r.exemplars.end());
    return r;
  }
  Result<ApResult> r = abstraction(set, a, sparse_k);
  if (!r) return r;
  cache_log["abstraction"] = "computed";
  if (ranks_of(a).rank() != 0) return r;  // rank 0 keeps the cache
  const std::int64_t n = static_cast<std::int64_t>(r.value().labels.size());
  if (Status s = write_npy_i64(path, {n}, r.value().labels.data()); !s) return s.error();
  if (Status s = build_detail::seal_cache_entry(path); !s) return s.error();
  return r;
}

}  // namespace posetree::build_detail
