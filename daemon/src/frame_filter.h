// Request filters (clip tags, excluded frame ranges) as the sorted spans of library frames a
// request may use, resolved once per request into the workspace's buffers, without allocating.
#pragma once

#include <cstdint>

#include "handlers.h"

namespace posetree::daemon::detail {

// Resolves `filter` into ws.allowed (sorted, disjoint spans) and ws.allowed_frames (their frame
// count); ws.filtered is false, with every frame allowed, when the filter is absent or empty.
// A tag the index does not have or a range outside its clip is an error whose message starts
// with `what` and names the field.
bool resolve_filter(const ServedIndex& index, const pr::Filter* filter, const char* what,
                    const Limits& limits, Workspace& ws, Outcome& failure);

// Keeps of ws.spans (sorted, disjoint) only their allowed frames, pieces of at least `min_length`.
void restrict_spans(std::uint32_t min_length, Workspace& ws);

// collect_spans, cut to the allowed frames: a filter may cut a segment into pieces, each of which
// must then be at least `min_length` long.
void collect_allowed_spans(const ServedIndex& index, std::uint32_t min_length, Workspace& ws);

// Sets ws.frame_marks to `flag` on the allowed frames: 1 before a scan, 0 after (it costs the
// allowed frames, not the library).
void mark_allowed_frames(std::uint8_t flag, Workspace& ws);

// Whether library frame `frame` is allowed (a binary search over ws.allowed).
bool frame_allowed(const Workspace& ws, std::int64_t frame);

}  // namespace posetree::daemon::detail
