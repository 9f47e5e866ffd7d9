#include <algorithm>
#include <cmath>
#include <cstring>

#include "code_scan.h"
#include "handlers.h"
#include "knn_lists.h"

namespace posetree::daemon::detail {
namespace {

// A query_type without its query: the Verifier allows it (a union value is optional).
bool absent_query(Workspace& ws, const char* type_name, Outcome& failure) {
  failure =
      fail(ws, pr::StatusCode::Malformed, "knn: query_type is %s but query is absent", type_name);
  return false;
}

// The query's code into ws.query_code.
bool resolve_query(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                   Workspace& ws, Outcome& failure) {
  switch (request.query_type()) {
    case pr::KnnQuery::FrameQuery: {
      const pr::FrameQuery* query = request.query_as_FrameQuery();
      if (query == nullptr) return absent_query(ws, "FrameQuery", failure);
      const pr::FrameRef* ref = query->motion();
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
      const pr::CodeQuery* query = request.query_as_CodeQuery();
      if (query == nullptr) return absent_query(ws, "CodeQuery", failure);
      const fb::Vector<float>* code = query->code();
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
    case pr::KnnQuery::WindowQuery: {
      const pr::WindowQuery* query = request.query_as_WindowQuery();
      if (query == nullptr) return absent_query(ws, "WindowQuery", failure);
      return encode_window(index, *query, limits, ws, failure);
    }
    default:
      failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: no query (frame, code or window)");
      return false;
  }
}

// Scores every frame in the request's scope into ws.scored.
bool score_scope(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                 Workspace& ws, ScoreRange& range, Outcome& failure) {
  const float* query = ws.query_code.data();
  switch (request.scope()) {
    case pr::Scope::Library:
      if (const CodeListsView* lists = index.view().code_lists(); lists && !request.exact()) {
        score_nearest_lists(index, *lists, query, ws, range);
        return true;
      }
      ws.scored.resize(static_cast<std::size_t>(index.frame_count()));
      score_run(index.view().code(0), 0, index.frame_count(), query, ws.scored.data(), range);
      return true;
    case pr::Scope::Region: {
      if (!mark_region(index, request.region_tree(), request.region_nodes(), limits, ws, failure))
        return false;
      collect_spans(index, 1, ws);
      clear_marks(ws);
      std::size_t total = 0;
      for (const FrameSpan& span : ws.spans)
        total += static_cast<std::size_t>(span.end - span.start);
      ws.scored.resize(total);
      Workspace::Scored* out = ws.scored.data();
      for (const FrameSpan& span : ws.spans) {
        score_run(index.view().code(span.start), span.start, span.end - span.start, query, out,
                  range);
        out += span.end - span.start;
      }
      return true;
    }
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
      ws.scored.resize(motions->size());
      for (std::uint32_t i = 0; i < motions->size(); ++i) {
        std::int64_t frame = 0;
        if (!resolve_frame(index, *motions->Get(i), "knn: motions[]", frame, ws, failure))
          return false;
        score_run(index.view().code(frame), frame, 1, query, &ws.scored[i], range);
      }
      return true;
    }
  }
  failure = fail(ws, pr::StatusCode::InvalidArgument, "knn: unknown scope %d",
                 static_cast<int>(request.scope()));
  return false;
}

// A distance's bits, which order non-negative floats (+inf included) as their values. A NaN
// (a code read from a file changed under the daemon) ranks as +inf, so it can neither index past
// the buckets nor break the sort's ordering.
std::uint32_t key_of(float distance) {
  constexpr std::uint32_t kInfinity = 0x7f800000u;
  std::uint32_t key = 0;
  std::memcpy(&key, &distance, sizeof key);
  return key > kInfinity ? kInfinity : key;
}

// The bucket of `key` for keys from `lowest` spread by `shift`, clamped to the last bucket.
std::uint32_t bucket_of(std::uint32_t key, std::uint32_t lowest, int shift, std::uint32_t buckets) {
  const std::uint32_t b = key > lowest ? (key - lowest) >> shift : 0;
  return b < buckets ? b : buckets - 1;
}

// Sets ws.blocked to `flag` for the frames of `frame`'s clip closer than `apart_by` to it.
void flag_neighbourhood(const ServedIndex& index, std::int32_t frame, std::int32_t clip,
                        std::int64_t apart_by, std::uint8_t flag, Workspace& ws) {
  const std::int64_t first = index.first_frame(clip);
  const std::int64_t clip_end = first + index.view().clips()[clip].frame_count;
  const std::int64_t from = std::max(first, frame - (apart_by - 1));
  const std::int64_t to = std::min(clip_end, frame + apart_by);
  std::fill(ws.blocked.begin() + from, ws.blocked.begin() + to, flag);
}

// Greedy selection over every candidate, nearest first (Scored's order): a frame is taken unless
// an earlier result of its clip lies closer than `apart_by` frames. The order is made lazily: a
// counting sort spreads the candidates over up to kBuckets buckets of their distance's bits, and
// only the buckets the greedy reaches are sorted, so the work follows how far down the order
// the k-th result lies. Taken frames' neighbourhoods are flagged in ws.blocked; each frame is
// flagged at most twice, as results of one clip are at least apart_by apart.
void take_greedily(const ServedIndex& index, std::uint32_t k, std::int64_t apart_by,
                   const ScoreRange& range, Workspace& ws) {
  constexpr std::uint32_t kBuckets = 4096;
  const std::size_t m = ws.scored.size();
  if (m == 0) return;
  const Workspace::Scored* s = ws.scored.data();
  const std::uint32_t lowest = std::min(key_of(range.lowest), key_of(range.highest));
  const std::uint32_t highest = key_of(range.highest);
  int shift = 0;
  while (((highest - lowest) >> shift) >= kBuckets) ++shift;
  // end[b] = where bucket b ends in ws.bucketed, once the scatter below has run.
  std::vector<std::uint32_t>& end = ws.histogram;
  end.assign(kBuckets, 0);
  for (std::size_t i = 0; i < m; ++i) {
    const std::uint32_t b = bucket_of(key_of(s[i].distance), lowest, shift, kBuckets);
    if (b + 1 < kBuckets) ++end[b + 1];
  }
  for (std::uint32_t b = 1; b < kBuckets; ++b) end[b] += end[b - 1];
  ws.bucketed.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    const std::uint32_t key = key_of(s[i].distance);
    Workspace::Scored& slot = ws.bucketed[end[bucket_of(key, lowest, shift, kBuckets)]++];
    slot = s[i];
    std::memcpy(&slot.distance, &key, sizeof key);  // NaN became +inf
  }
  Workspace::Scored* ordered = ws.bucketed.data();
  std::uint32_t begin = 0;
  for (std::uint32_t b = 0; b < kBuckets && ws.matches.size() < k; begin = end[b++]) {
    std::sort(ordered + begin, ordered + end[b]);
    for (std::uint32_t i = begin; i < end[b] && ws.matches.size() < k; ++i) {
      const std::int32_t frame = ordered[i].frame;
      if (ws.blocked[static_cast<std::size_t>(frame)]) continue;
      const std::int32_t clip = index.clip_of(frame);
      ws.matches.emplace_back(static_cast<std::uint32_t>(clip),
                              static_cast<std::uint32_t>(frame - index.first_frame(clip)),
                              std::sqrt(ordered[i].distance));
      ws.match_frames.push_back(frame);
      flag_neighbourhood(index, frame, clip, apart_by, 1, ws);
    }
  }
}

// Undoes take_greedily's flags and results.
void clear_taken(const ServedIndex& index, std::int64_t apart_by, Workspace& ws) {
  for (const std::int32_t frame : ws.match_frames)
    flag_neighbourhood(index, frame, index.clip_of(frame), apart_by, 0, ws);
  ws.matches.clear();
  ws.match_frames.clear();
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
  ScoreRange range;
  if (!score_scope(index, request, limits, ws, range, failure)) return failure;

  const std::int64_t apart_by = std::max(gap, 1);
  take_greedily(index, k, apart_by, range, ws);
  fb::FlatBufferBuilder& b = ws.builder;
  const auto matches = b.CreateVectorOfStructs(ws.matches.data(), ws.matches.size());
  const auto code = b.CreateVector(ws.query_code.data(), ws.query_code.size());
  clear_taken(index, apart_by, ws);
  return done(pr::ResponseBody::KnnResponse,
              pr::CreateKnnResponse(b, matches, ws.scored.size(), code));
}

}  // namespace posetree::daemon::detail
