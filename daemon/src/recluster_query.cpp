#include <chrono>
#include <cmath>

#include <Eigen/Core>

#include "frame_filter.h"
#include "handlers.h"
#include "posetree/abstraction/affinity_propagation.h"

namespace posetree::daemon::detail {
namespace {

// Thrown from AP's progress callback to stop a run nobody waits for.
struct ReclusterAbandoned {};

// The motions to cluster into ws.motions / ws.motion_frames: the list, or the region's segments.
bool collect_motions(const ServedIndex& index, const pr::ReclusterRequest& request,
                     const Limits& limits, Workspace& ws, Outcome& failure) {
  ws.motions.clear();
  ws.motion_frames.clear();
  if (!resolve_filter(index, request.filter(), "recluster", limits, ws, failure)) return false;
  if (request.motions() != nullptr && request.motions()->size() > 0) {
    const auto* motions = request.motions();
    if (motions->size() > limits.max_recluster) {
      failure = fail(ws, pr::StatusCode::Oversized, "recluster: %u motions, more than the limit %u",
                     motions->size(), limits.max_recluster);
      return false;
    }
    for (std::uint32_t i = 0; i < motions->size(); ++i) {
      std::int64_t frame = 0;
      if (!resolve_frame(index, *motions->Get(i), "recluster: motions[]", frame, ws, failure))
        return false;
      if (!frame_allowed(ws, frame)) continue;  // the filter leaves it out
      ws.motions.push_back(*motions->Get(i));
      ws.motion_frames.push_back(frame);
    }
    return true;
  }
  if (!mark_region(index, request.region_tree(), request.region_nodes(), limits, ws, failure))
    return false;
  collect_allowed_spans(index, request.min_length(), ws);
  clear_marks(ws);
  if (ws.spans.size() > limits.max_recluster) {
    failure = fail(ws, pr::StatusCode::Oversized,
                   "recluster: the region has %zu segments, more than the limit %u",
                   ws.spans.size(), limits.max_recluster);
    return false;
  }
  for (const FrameSpan& s : ws.spans) {
    const std::int64_t centre = (s.start + s.end - 1) / 2;
    ws.motions.emplace_back(static_cast<std::uint32_t>(s.clip),
                            static_cast<std::uint32_t>(centre - index.first_frame(s.clip)));
    ws.motion_frames.push_back(centre);
  }
  return true;
}

}  // namespace

Outcome handle_recluster(const ServedIndex& index, const pr::ReclusterRequest& request,
                         const Limits& limits, Workspace& ws) {
  if (!index.view().has_codes())
    return fail(ws, pr::StatusCode::Unavailable, "recluster: this index has no codes");
  ApOptions options;
  options.threads = 1;  // the daemon's parallelism is its workers
  options.damping = request.damping();
  options.delta = request.preference_factor();
  if (request.preference().has_value()) options.preference = *request.preference();
  if (options.preference && !std::isfinite(*options.preference))
    return fail(ws, pr::StatusCode::InvalidArgument, "recluster: preference is not finite");
  if (!std::isfinite(options.delta))
    return fail(ws, pr::StatusCode::InvalidArgument, "recluster: preference_factor is not finite");
  if (request.max_iter() == 0 || request.max_iter() > limits.max_ap_iterations)
    return fail(ws, pr::StatusCode::InvalidArgument, "recluster: max_iter = %u, must be 1..%u",
                request.max_iter(), limits.max_ap_iterations);
  options.max_iter = static_cast<int>(request.max_iter());
  options.convergence_iter = static_cast<int>(request.convergence_iter());
  if (const Status valid = validate_ap_options(options); !valid)
    return fail(ws, pr::StatusCode::InvalidArgument, "recluster: %s",
                valid.error().message.c_str());
  Outcome failure;
  if (!collect_motions(index, request, limits, ws, failure)) return failure;
  const auto m = static_cast<std::int64_t>(ws.motions.size());
  if (m == 0) return fail(ws, pr::StatusCode::InvalidArgument, "recluster: no motions");
  // Early stopping is the client's to disable (convergence_iter >= max_iter), so the bound is on
  // the most work the request may do.
  const auto work =
      static_cast<std::uint64_t>(m) * static_cast<std::uint64_t>(m) * request.max_iter();
  if (work > limits.max_recluster_work)
    return fail(ws, pr::StatusCode::Oversized,
                "recluster: %lld motions x %u iterations is %llu updates, more than the limit "
                "%llu; ask for fewer motions or iterations",
                static_cast<long long>(m), request.max_iter(),
                static_cast<unsigned long long>(work),
                static_cast<unsigned long long>(limits.max_recluster_work));

  // AP's matrices are per request: recluster is bounded by max_recluster, not allocation-free.
  using Code = Eigen::Matrix<float, kCodeDimension, 1>;
  std::vector<double> similarity(static_cast<std::size_t>(m * m), 0.0);
  for (std::int64_t a = 0; a < m; ++a) {
    const Eigen::Map<const Code> za(index.view().code(ws.motion_frames[a]));
    for (std::int64_t b = a + 1; b < m; ++b) {
      const Eigen::Map<const Code> zb(index.view().code(ws.motion_frames[b]));
      const double s = -static_cast<double>((za - zb).squaredNorm());
      similarity[a * m + b] = similarity[b * m + a] = s;
    }
  }
  // Checked every iteration: nobody waits for the answer any more, so the worker moves on.
  options.progress = [&](const ApProgress&) {
    if ((ws.stopping != nullptr && ws.stopping->load(std::memory_order_relaxed)) ||
        std::chrono::steady_clock::now() > ws.deadline)
      throw ReclusterAbandoned();
  };
  Result<ApResult> ap = Error{"recluster: not run"};
  try {
    ap = affinity_propagation(std::move(similarity), m, options);
  } catch (const ReclusterAbandoned&) {
    return fail(ws, pr::StatusCode::Internal,
                "recluster: stopped early (the client's timeout passed or the daemon is stopping)");
  }
  if (!ap) return fail(ws, pr::StatusCode::Internal, "recluster: %s", ap.error().message.c_str());

  // Clusters in exemplar order; a point AP left unassigned becomes its own cluster.
  std::vector<std::int64_t> cluster_of_exemplar(static_cast<std::size_t>(m), -1);
  std::vector<std::vector<std::uint32_t>> members;
  std::vector<std::uint32_t> exemplars;
  for (const std::int64_t e : ap.value().exemplars) {
    cluster_of_exemplar[e] = static_cast<std::int64_t>(exemplars.size());
    exemplars.push_back(static_cast<std::uint32_t>(e));
    members.emplace_back();
  }
  std::vector<std::uint32_t> labels(static_cast<std::size_t>(m));
  for (std::int64_t i = 0; i < m; ++i) {
    std::int64_t c = ap.value().labels[i] >= 0 ? cluster_of_exemplar[ap.value().labels[i]] : -1;
    if (c < 0) {
      c = static_cast<std::int64_t>(exemplars.size());
      exemplars.push_back(static_cast<std::uint32_t>(i));
      members.emplace_back();
    }
    labels[i] = static_cast<std::uint32_t>(c);
    members[c].push_back(static_cast<std::uint32_t>(i));
  }
  fb::FlatBufferBuilder& b = ws.builder;
  std::vector<fb::Offset<pr::Cluster>> clusters;
  for (std::size_t c = 0; c < exemplars.size(); ++c)
    clusters.push_back(pr::CreateCluster(b, exemplars[c], b.CreateVector(members[c])));
  const auto motions = b.CreateVectorOfStructs(ws.motions.data(), ws.motions.size());
  return done(
      pr::ResponseBody::ReclusterResponse,
      pr::CreateReclusterResponse(b, motions, b.CreateVector(labels), b.CreateVector(clusters),
                                  static_cast<std::uint32_t>(ap.value().iterations),
                                  ap.value().converged, ap.value().preference));
}

}  // namespace posetree::daemon::detail
