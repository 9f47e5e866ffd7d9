#include <algorithm>
#include <cmath>

#include "handlers.h"

namespace posetree::daemon::detail {
namespace {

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

// Squared distance of two codes: 8 running sums, so the compiler vectorizes it without
// -ffast-math; an AVX2 build of the same loop is taken where the CPU has it.
template <int kLanes>
float squared_distance_lanes(const float* __restrict a, const float* __restrict b) {
  float sum[kLanes] = {};
  for (int d = 0; d < kCodeDimension; d += kLanes) {
    for (int j = 0; j < kLanes; ++j) {
      const float x = a[d + j] - b[d + j];
      sum[j] += x * x;
    }
  }
  float total = 0;
  for (int j = 0; j < kLanes; ++j) total += sum[j];
  return total;
}

__attribute__((target("avx2"))) float squared_distance_avx2(const float* a, const float* b) {
  return squared_distance_lanes<8>(a, b);
}

float squared_distance(const float* a, const float* b) {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2 ? squared_distance_avx2(a, b) : squared_distance_lanes<8>(a, b);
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

  const std::size_t m = ws.candidates.size();
  ws.scored.resize(m);
  for (std::size_t i = 0; i < m; ++i)
    ws.scored[i] = {squared_distance(index.view().code(ws.candidates[i]), ws.query_code.data()),
                    ws.candidates[i]};
  // Greedy selection over the candidates nearest first. Each accepted result rules out at most
  // 2 (gap - 1) others of its clip, so the nearest k (2 gap - 1) always hold the greedy answer over
  // all of them (a prefix of the order yields a prefix of the greedy); only repeated candidates
  // can need more, and then the pool doubles. A heap hands the pool out nearest first.
  const int apart_by = std::max(gap, 1);
  const auto farther = [](const Workspace::Scored& a, const Workspace::Scored& b) { return b < a; };
  const std::uint64_t span = 2 * static_cast<std::uint64_t>(apart_by) - 1;
  std::size_t pool =
      static_cast<std::size_t>(std::min<std::uint64_t>(m, static_cast<std::uint64_t>(k) * span));
  for (;;) {
    std::nth_element(ws.scored.begin(), ws.scored.begin() + static_cast<std::ptrdiff_t>(pool),
                     ws.scored.end());
    auto heap_end = ws.scored.begin() + static_cast<std::ptrdiff_t>(pool);
    std::make_heap(ws.scored.begin(), heap_end, farther);
    ws.matches.clear();
    ws.match_frames.clear();
    while (heap_end != ws.scored.begin() && ws.matches.size() < k) {
      std::pop_heap(ws.scored.begin(), heap_end, farther);
      --heap_end;
      const Workspace::Scored best = *heap_end;
      const std::int32_t frame = best.frame;
      const std::int32_t clip = index.clip_of(frame);
      bool apart = true;
      for (std::size_t j = 0; j < ws.matches.size() && apart; ++j) {
        apart = ws.matches[j].clip() != static_cast<std::uint32_t>(clip) ||
                std::abs(ws.match_frames[j] - frame) >= apart_by;
      }
      if (!apart) continue;
      ws.matches.emplace_back(static_cast<std::uint32_t>(clip),
                              static_cast<std::uint32_t>(frame - index.first_frame(clip)),
                              std::sqrt(best.distance));
      ws.match_frames.push_back(frame);
    }
    if (ws.matches.size() == k || pool == m) break;
    pool = std::min(m, 2 * pool);
  }
  fb::FlatBufferBuilder& b = ws.builder;
  const auto matches = b.CreateVectorOfStructs(ws.matches.data(), ws.matches.size());
  const auto code = b.CreateVector(ws.query_code.data(), ws.query_code.size());
  return done(pr::ResponseBody::KnnResponse, pr::CreateKnnResponse(b, matches, m, code));
}

}  // namespace posetree::daemon::detail
