// The KNN scan: squared distances from one query code to a run of stored codes.
#pragma once

#include <cstdint>

#include "posetree/daemon/query_handler.h"
#include "posetree/format/code_lists.h"
#include "posetree/format/quantized_codes.h"

namespace posetree::daemon::detail {

// The least and greatest distance scored so far (what the selection's buckets span).
struct ScoreRange {
  float lowest = __builtin_inff();
  float highest = 0.0f;
};

// out[i] = {squared distance of codes[i] to query, first + i} for i < count, where codes holds
// `count` consecutive codes of kCodeDimension floats (frames first, first + 1, ...); widens
// `range` to the distances.
void score_run(const float* codes, std::int64_t first, std::int64_t count, const float* query,
               Workspace::Scored* out, ScoreRange& range);

// As score_run, from the 8-bit copy: `codes` holds the copies of frames first, first + 1, ...,
// and out[i].distance is the squared distance of frame first + i's copy to the query, where
// query_offset[d] = query[d] - offset[d] (the copy's offsets).
void score_run_quantized(const std::uint8_t* codes, const float* step, std::int64_t first,
                         std::int64_t count, const float* query_offset, Workspace::Scored* out,
                         ScoreRange& range);

// How KNN's lists are scored: exactly, from the float codes, or approximately, from their 8-bit
// copy (each distance then within `quantized->error_bound` of the exact one).
struct CodeScorer {
  const float* codes = nullptr;  // the index's N x 128
  const float* query = nullptr;
  const QuantizedCodesView* quantized = nullptr;  // null: exact
  const float* query_offset = nullptr;            // with `quantized`

  // Scores `run`, whose copies start at `position` of the 8-bit copy.
  void run(const CodeRun& run, std::size_t position, Workspace::Scored* out,
           ScoreRange& range) const {
    if (quantized != nullptr) {
      score_run_quantized(quantized->codes + position * kCodeDimension, quantized->step, run.first,
                          run.count, query_offset, out, range);
    } else {
      score_run(codes + std::size_t{run.first} * kCodeDimension, run.first, run.count, query, out,
                range);
    }
  }
};

}  // namespace posetree::daemon::detail
