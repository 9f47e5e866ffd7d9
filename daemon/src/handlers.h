// What the request handlers share; private to the daemon library.
#pragma once

#include <cstdint>

#include "posetree/daemon/query_handler.h"

namespace posetree::daemon::detail {

namespace fb = flatbuffers;
namespace pr = posetree::protocol;

// A handler's result: ok with a body, or an error whose text is in ws.message.
struct Outcome {
  pr::StatusCode status = pr::StatusCode::Ok;
  pr::ResponseBody type = pr::ResponseBody::NONE;
  fb::Offset<void> body;
};

Outcome fail(Workspace& ws, pr::StatusCode code, const char* format, ...)
    __attribute__((format(printf, 3, 4)));

template <class T>
Outcome done(pr::ResponseBody type, fb::Offset<T> body) {
  return Outcome{pr::StatusCode::Ok, type, body.Union()};
}

// A (clip, frame) reference as a library frame, or an OutOfRange failure naming `field`.
bool resolve_frame(const ServedIndex& index, const pr::FrameRef& ref, const char* field,
                   std::int64_t& frame, Workspace& ws, Outcome& failure);

// The tree `ref` names (absent: the top tree), or nullptr with an OutOfRange failure whose
// message starts with `field`.
const ServedTree* resolve_tree(const ServedIndex& index, const pr::TreeRef* ref, const char* field,
                               Workspace& ws, Outcome& failure);

// Marks the level-0 exemplars below `nodes` of the tree `ref` names in ws.marked /
// ws.marked_list, and the tree's leaves among them in ws.marked_leaves; clear_marks undoes it.
bool mark_region(const ServedIndex& index, const pr::TreeRef* ref,
                 const fb::Vector<std::int32_t>* nodes, const Limits& limits, Workspace& ws,
                 Outcome& failure);
void clear_marks(Workspace& ws);
// The marked region's segments (maximal runs of consecutive frames of one clip whose exemplars
// are marked), in frame order, at least `min_length` frames long, into ws.spans.
void collect_spans(const ServedIndex& index, std::uint32_t min_length, Workspace& ws);

// A raw window's frame count, from its `joints` x 3 positions a frame; false (naming
// window.positions) when they are not a whole number of frames or more than the limit allows.
bool window_frame_count(const fb::Vector<float>* positions, std::uint32_t joints,
                        const Limits& limits, Workspace& ws, std::uint32_t& frames,
                        Outcome& failure);

// `values` (window.`field`, `joints` x 3 a frame) into `out` as doubles, or false naming the
// frame and joint of the first value not finite.
bool read_finite_window(const fb::Vector<float>& values, const char* field, std::uint32_t joints,
                        std::vector<double>& out, Workspace& ws, Outcome& failure);

// A window sent as a source skeleton's joints (WindowQuery.joint_names): mapped to the 16 joints
// and turned Y up as the importer does, into ws.window_xyz; `frames` is its frame count.
bool map_skeleton_window(const pr::WindowQuery& query, const Limits& limits, Workspace& ws,
                         std::uint32_t& frames, Outcome& failure);

// Normalizes and encodes a client's raw window into ws.query_code (its centre frame's code).
bool encode_window(const ServedIndex& index, const pr::WindowQuery& query, const Limits& limits,
                   Workspace& ws, Outcome& failure);

Outcome handle_info(const ServedIndex& index, const Limits& limits, Workspace& ws);
Outcome handle_tree(const ServedIndex& index, const pr::TreeRef* ref, Workspace& ws);
Outcome handle_center(const ServedIndex& index, const pr::CenterViewRequest& request,
                      Workspace& ws);
Outcome handle_poses(const ServedIndex& index, const pr::PosesRequest& request,
                     const Limits& limits, Workspace& ws);
Outcome handle_clip(const ServedIndex& index, const pr::ClipRequest& request, const Limits& limits,
                    Workspace& ws);
Outcome handle_stats(const RequestStats& stats, Workspace& ws);
Outcome handle_region(const ServedIndex& index, const pr::RegionRequest& request,
                      const Limits& limits, Workspace& ws);
Outcome handle_knn(const ServedIndex& index, const pr::KnnRequest& request, const Limits& limits,
                   Workspace& ws);
Outcome handle_recluster(const ServedIndex& index, const pr::ReclusterRequest& request,
                         const Limits& limits, Workspace& ws);

}  // namespace posetree::daemon::detail
