#include <algorithm>
#include <cmath>
#include <cstring>

#include "code_scan.h"
#include "frame_filter.h"
#include "handlers.h"
#include "knn_lists.h"
#include "knn_refine.h"
#include "knn_selection.h"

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

// A filter that keeps at least 1 / kListOrderShare of the frames is scored from the 8-bit copy in
// the copy's own order (a byte of marks read per frame of the library, but sequential copies);
// fewer, span by span through each frame's place in the copy (bench-handlers --types knn-filter:
// at 10^6 frames the spans cost 3-4 times as much per frame as the copy's order).
constexpr std::int64_t kListOrderShare = 32;

// Scores every frame of `spans` exactly, in order, into ws.scored.
void score_spans(const ServedIndex& index, const std::vector<FrameSpan>& spans, const float* query,
                 Workspace& ws, ScoreRange& range) {
  std::size_t total = 0;
  for (const FrameSpan& span : spans) total += static_cast<std::size_t>(span.end - span.start);
  ws.scored.resize(total);
  Workspace::Scored* out = ws.scored.data();
  for (const FrameSpan& span : spans) {
    score_run(index.view().code(span.start), span.start, span.end - span.start, query, out, range);
    out += span.end - span.start;
  }
}

// Walks the allowed frames a fixed distance ahead of the scoring and prefetches their copies: a
// selective filter's pieces lie apart in the copy (a few frames each), so each would otherwise
// wait for its own cache misses (bench-handlers --types knn-filter --keep 0.01).
class CopyPrefetcher {
 public:
  static constexpr int kAhead = 32;  // frames: about 64 cache lines in flight
  CopyPrefetcher(const std::vector<FrameSpan>& spans, const std::uint32_t* position,
                 const std::uint8_t* codes)
      : spans_(spans), position_(position), codes_(codes) {
    frame_ = spans.empty() ? 0 : spans[0].start;
    advance(kAhead);
  }
  // Prefetches the copies of the next `frames` allowed frames.
  void advance(std::int64_t frames) {
    for (; frames > 0 && span_ < spans_.size(); --frames) {
      while (frame_ >= spans_[span_].end) {
        if (++span_ == spans_.size()) return;
        frame_ = spans_[span_].start;
      }
      const std::uint8_t* code = codes_ + std::size_t{position_[frame_++]} * kCodeDimension;
      static_assert(kCodeDimension == 128, "a copy is two cache lines");
      __builtin_prefetch(code);
      __builtin_prefetch(code + 64);
    }
  }

 private:
  const std::vector<FrameSpan>& spans_;
  const std::uint32_t* position_;
  const std::uint8_t* codes_;
  std::size_t span_ = 0;
  std::int64_t frame_ = 0;
};

// As score_spans, from the 8-bit copy with `scorer`: frames whose copies lie side by side (within
// one of the lists' runs) are scored as one piece.
void score_spans_quantized(const ServedIndex& index, const std::vector<FrameSpan>& spans,
                           const CodeScorer& scorer, Workspace& ws, ScoreRange& range) {
  std::size_t total = 0;
  for (const FrameSpan& span : spans) total += static_cast<std::size_t>(span.end - span.start);
  ws.scored.resize(total);
  Workspace::Scored* out = ws.scored.data();
  const std::uint32_t* position = index.quantized_positions().data();
  CopyPrefetcher ahead(spans, position, scorer.quantized->codes);
  for (const FrameSpan& span : spans) {
    for (std::int64_t f = span.start; f < span.end;) {
      std::int64_t g = f + 1;
      while (g < span.end && position[g] == position[g - 1] + 1) ++g;
      ahead.advance(g - f);
      const CodeRun piece{static_cast<std::uint32_t>(f), static_cast<std::uint32_t>(g - f)};
      scorer.run(piece, position[f], out, range);
      out += g - f;
      f = g;
    }
  }
}

// Scores every frame in the request's scope into ws.scored: over the library with `scorer`
// where the index has lists, a region's or a list's frames exactly; with a filter, only its
// allowed frames, every one of them.
bool score_scope(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                 const CodeScorer& scorer, Workspace& ws, ScoreRange& range, Outcome& failure) {
  const float* query = ws.query_code.data();
  switch (request.scope()) {
    case pr::Scope::Library:
      if (ws.filtered && scorer.quantized &&
          ws.allowed_frames * kListOrderShare >= index.frame_count()) {
        // Many frames: the copy in its own order, list by list, skipping frames not allowed.
        mark_allowed_frames(1, ws);
        score_every_list(*index.view().code_lists(), scorer, ws, range, ws.frame_marks.data());
        mark_allowed_frames(0, ws);
        return true;
      } else if (ws.filtered && scorer.quantized) {  // few: their spans' copies
        score_spans_quantized(index, ws.allowed, scorer, ws, range);
        return true;
      } else if (ws.filtered) {
        score_spans(index, ws.allowed, query, ws, range);
        return true;
      } else if (const CodeListsView* lists = index.view().code_lists();
                 lists && !request.exact()) {
        score_nearest_lists(*lists, scorer, ws, range);
        return true;
      } else if (lists && scorer.quantized) {  // every copy, a quarter of the bytes
        score_every_list(*lists, scorer, ws, range);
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
      if (ws.filtered) restrict_spans(1, ws);
      score_spans(index, ws.spans, query, ws, range);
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
      std::size_t kept = 0;
      for (std::uint32_t i = 0; i < motions->size(); ++i) {
        std::int64_t frame = 0;
        if (!resolve_frame(index, *motions->Get(i), "knn: motions[]", frame, ws, failure))
          return false;
        if (frame_allowed(ws, frame))
          score_run(index.view().code(frame), frame, 1, query, &ws.scored[kept++], range);
      }
      ws.scored.resize(kept);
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
  if (!resolve_filter(index, request.filter(), "knn", limits, ws, failure)) return failure;
  const std::int64_t apart_by = std::max(gap, 1);
  const CodeScorer exact{index.view().code(0), ws.query_code.data()};
  // The 8-bit copy first over the library (a filter's allowed frames too).
  const QuantizedCodesView* quantized = index.quantized_codes();
  const bool approximate = quantized != nullptr && request.scope() == pr::Scope::Library;
  CodeScorer scorer = exact;
  if (approximate) {
    for (int d = 0; d < kCodeDimension; ++d)
      ws.query_offset[d] = ws.query_code[d] - quantized->offset[d];
    scorer.quantized = quantized;
    scorer.query_offset = ws.query_offset.data();
  }
  ScoreRange range;
  if (!score_scope(index, request, limits, scorer, ws, range, failure)) return failure;
  const std::size_t candidates = ws.scored.size();
  if (approximate)
    take_rescored(index, exact, quantized->error_bound, k, apart_by, range, ws);
  else
    take_greedily(index, k, apart_by, range, ws);
  fb::FlatBufferBuilder& b = ws.builder;
  const auto matches = b.CreateVectorOfStructs(ws.matches.data(), ws.matches.size());
  const auto code = b.CreateVector(ws.query_code.data(), ws.query_code.size());
  fb::Offset<fb::Vector<std::uint8_t>> mirrored;  // an index with mirrors flags each match
  if (const ClipMirrorsView* mirrors = index.view().clip_mirrors()) {
    std::uint8_t* flags = nullptr;
    mirrored = b.CreateUninitializedVector(ws.matches.size(), &flags);
    for (std::size_t i = 0; i < ws.matches.size(); ++i)
      flags[i] = mirrors->mirrored(ws.matches[i].clip()) ? 1 : 0;
  }
  clear_taken(index, apart_by, ws);
  return done(pr::ResponseBody::KnnResponse,
              pr::CreateKnnResponse(b, matches, candidates, code, mirrored));
}

}  // namespace posetree::daemon::detail
