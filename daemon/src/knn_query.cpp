#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "handlers.h"

namespace posetree::daemon::detail {
namespace {

using Code = Eigen::Matrix<float, kCodeDimension, 1>;

// The query's code into ws.query_code.
bool resolve_query(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                   Workspace& ws, Outcome& failure) {
  switch (request.query_type()) {
    case pr::KnnQuery::FrameQuery: {
      const pr::FrameRef* ref = request.query_as_FrameQuery()->motion();
      if (ref == nullptr) {
        failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: the frame query has no motion");
        return false;
      }
      std::int64_t frame = 0;
      if (!resolve_frame(index, *ref, "knn: query", frame, ws, failure)) return false;
      const float* code = index.view().code(frame);
      std::copy(code, code + kCodeDimension, ws.query_code.begin());
      return true;
    }
    case pr::KnnQuery::CodeQuery: {
      const fb::Vector<float>* code = request.query_as_CodeQuery()->code();
      if (code == nullptr || code->size() != kCodeDimension) {
        failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: the code has %u values, not %d",
                       code ? code->size() : 0u, kCodeDimension);
        return false;
      }
      for (std::uint32_t i = 0; i < code->size(); ++i) {
        const float v = code->Get(i);
        if (!std::isfinite(v)) {
          failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: code[%u] is not finite", i);
          return false;
        }
        ws.query_code[i] = v;
      }
      return true;
    }
    case pr::KnnQuery::WindowQuery:
      return encode_window(index, *request.query_as_WindowQuery(), limits, ws, failure);
    default:
      failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: no query (frame, code or window)");
      return false;
  }
}

// The frames to rank into ws.candidates.
bool collect_candidates(const ServedIndex& index, const pr::KnnRequest& request,
                        const Limits& limits, Workspace& ws, Outcome& failure) {
  ws.candidates.clear();
  switch (request.scope()) {
    case pr::Scope::Library:
      for (std::int64_t f = 0; f < index.frame_count(); ++f)
        ws.candidates.push_back(static_cast<std::int32_t>(f));
      return true;
    case pr::Scope::Region:
      if (!mark_region(index, request.region_nodes(), limits, ws, failure)) return false;
      collect_spans(index, 1, ws);
      clear_marks(ws);
      for (const FrameSpan& s : ws.spans) {
        for (std::int64_t f = s.start; f < s.end; ++f)
          ws.candidates.push_back(static_cast<std::int32_t>(f));
      }
      return true;
    case pr::Scope::Motions: {
      const fb::Vector<const pr::FrameRef*>* motions = request.motions();
      if (motions == nullptr || motions->size() == 0) {
        failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: scope Motions without motions");
        return false;
      }
      if (motions->size() > limits.max_list) {
        failure = fail(ws, pr::StatusCode::Oversized, "knn: %u motions, more than the limit %u",
                       motions->size(), limits.max_list);
        return false;
      }
      for (std::uint32_t i = 0; i < motions->size(); ++i) {
        std::int64_t frame = 0;
        if (!resolve_frame(index, *motions->Get(i), "knn: motions[]", frame, ws, failure))
          return false;
        ws.candidates.push_back(static_cast<std::int32_t>(frame));
      }
      return true;
    }
  }
  failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: unknown scope %d",
                 static_cast<int>(request.scope()));
  return false;
}

}  // namespace

Outcome handle_knn(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                   Workspace& ws) {
  if (!index.view().has_codes())
    return fail(ws, pr::StatusCode::Unavailable, "knn: this index has no codes");
  const std::uint32_t k = request.k();
  if (k == 0 || k > limits.max_k)
    return fail(ws, pr::StatusCode::InvalidArgument, "knn: k = %u, must be 1..%u", k, limits.max_k);
  const int gap = request.min_gap() < 0 ? index.window_frames() : request.min_gap();
  Outcome failure;
  if (!resolve_query(index, request, limits, ws, failure)) return failure;
  if (!collect_candidates(index, request, limits, ws, failure)) return failure;

  const Eigen::Map<const Code> query(ws.query_code.data());
  const std::size_t m = ws.candidates.size();
  ws.distances.resize(m);
  ws.order.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    const Eigen::Map<const Code> code(index.view().code(ws.candidates[i]));
    ws.distances[i] = (code - query).squaredNorm();
    ws.order[i] = static_cast<std::int32_t>(i);
  }
  const auto closer = [&](std::int32_t a, std::int32_t b) {
    return ws.distances[a] < ws.distances[b] ||
           (ws.distances[a] == ws.distances[b] && ws.candidates[a] < ws.candidates[b]);
  };
  // Each accepted result rules out at most 2 (gap - 1) others of its clip, so the best
  // k (2 gap - 1) candidates always hold the greedy answer over all of them.
  const std::uint64_t span = gap > 1 ? 2 * static_cast<std::uint64_t>(gap) - 1 : 1;
  const std::size_t pool =
      static_cast<std::size_t>(std::min<std::uint64_t>(m, static_cast<std::uint64_t>(k) * span));
  std::nth_element(ws.order.begin(), ws.order.begin() + static_cast<std::ptrdiff_t>(pool),
                   ws.order.end(), closer);
  std::sort(ws.order.begin(), ws.order.begin() + static_cast<std::ptrdiff_t>(pool), closer);

  ws.matches.clear();
  ws.match_frames.clear();
  for (std::size_t p = 0; p < pool && ws.matches.size() < k; ++p) {
    const std::int32_t i = ws.order[p];
    const std::int32_t frame = ws.candidates[i];
    const std::int32_t clip = index.clip_of(frame);
    bool apart = true;
    for (std::size_t j = 0; j < ws.matches.size() && apart; ++j) {
      apart = ws.matches[j].clip() != static_cast<std::uint32_t>(clip) ||
              std::abs(ws.match_frames[j] - frame) >= std::max(gap, 1);
    }
    if (!apart) continue;
    ws.matches.emplace_back(static_cast<std::uint32_t>(clip),
                            static_cast<std::uint32_t>(frame - index.first_frame(clip)),
                            std::sqrt(ws.distances[i]));
    ws.match_frames.push_back(frame);
  }
  fb::FlatBufferBuilder& b = ws.builder;
  const auto matches = b.CreateVectorOfStructs(ws.matches.data(), ws.matches.size());
  const auto code = b.CreateVector(ws.query_code.data(), ws.query_code.size());
  return done(pr::ResponseBody::KnnResponse, pr::CreateKnnResponse(b, matches, m, code));
}

}  // namespace posetree::daemon::detail
