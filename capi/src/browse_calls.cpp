// posetree_center_view, posetree_region, posetree_poses and posetree_clip: one request each
// through the daemon's handler, the reply copied into the caller's buffers.
#include "index_handle.h"

using namespace posetree::capi;

extern "C" {

void posetree_center_request_init(posetree_center_request* request) {
  *request = posetree_center_request{};
  request->struct_size = sizeof *request;
}

void posetree_center_result_init(posetree_center_result* result) {
  *result = posetree_center_result{};
  result->struct_size = sizeof *result;
}

posetree_status posetree_center_view(posetree_index* index, const posetree_center_request* request,
                                     posetree_center_result* result) {
  static const char* const call = "posetree_center_view";
  posetree_center_request q;
  posetree_center_request_init(&q);
  posetree_center_result r;
  posetree_center_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status)) return status;
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          return Body{pr::RequestBody::CenterViewRequest,
                      pr::CreateCenterViewRequest(b, q.exemplar).Union()};
        },
        [&](const pr::Response& response) {
          const auto* center = response.body_as_CenterViewResponse();
          const auto* counts = center->edge_counts();
          r.max_edge_count = center->max_edge_count();
          const bool fits = fill(r.edge_counts, r.edge_count_capacity, counts->data(),
                                 counts->size(), r.edge_count_count);
          write_struct(result, r);
          return fits ? POSETREE_OK
                      : too_small(call, "edge_counts", r.edge_count_count, r.edge_count_capacity);
        });
  });
}

void posetree_region_request_init(posetree_region_request* request) {
  *request = posetree_region_request{};
  request->struct_size = sizeof *request;
  request->min_length = 1;
  request->limit = 10000;
}

void posetree_region_result_init(posetree_region_result* result) {
  *result = posetree_region_result{};
  result->struct_size = sizeof *result;
}

posetree_status posetree_region(posetree_index* index, const posetree_region_request* request,
                                posetree_region_result* result) {
  static const char* const call = "posetree_region";
  posetree_region_request q;
  posetree_region_request_init(&q);
  posetree_region_result r;
  posetree_region_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status) ||
      !check_array(q.nodes, q.node_count, call, "nodes", status))
    return status;
  posetree_filter filter;
  if (!read_filter(q.filter, filter, call, status)) return status;
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          const auto nodes = array_vector(b, q.nodes, q.node_count);
          const auto allowed = filter_offset(b, filter);
          return Body{
              pr::RequestBody::RegionRequest,
              pr::CreateRegionRequest(b, nodes, q.min_length, q.limit, nullptr, allowed).Union()};
        },
        [&](const pr::Response& response) {
          static_assert(sizeof(posetree_segment) == sizeof(pr::Segment), "mirrors Segment");
          const auto* region = response.body_as_RegionResponse();
          r.total_segments = region->total_segments();
          r.total_frames = region->total_frames();
          const auto* segments = region->segments();
          const auto* exemplars = region->exemplars();
          const bool segments_fit =
              fill(r.segments, r.segment_capacity, segments ? segments->data() : nullptr,
                   segments ? segments->size() : 0, r.segment_count);
          const bool exemplars_fit =
              fill(r.exemplars, r.exemplar_capacity, exemplars ? exemplars->data() : nullptr,
                   exemplars ? exemplars->size() : 0, r.exemplar_count);
          write_struct(result, r);
          if (!segments_fit)
            return too_small(call, "segments", r.segment_count, r.segment_capacity);
          if (!exemplars_fit)
            return too_small(call, "exemplars", r.exemplar_count, r.exemplar_capacity);
          return POSETREE_OK;
        });
  });
}

void posetree_poses_request_init(posetree_poses_request* request) {
  *request = posetree_poses_request{};
  request->struct_size = sizeof *request;
}

void posetree_clip_request_init(posetree_clip_request* request) {
  *request = posetree_clip_request{};
  request->struct_size = sizeof *request;
  request->count = 0xFFFFFFFFu;
}

void posetree_positions_result_init(posetree_positions_result* result) {
  *result = posetree_positions_result{};
  result->struct_size = sizeof *result;
}

posetree_status posetree_poses(posetree_index* index, const posetree_poses_request* request,
                               posetree_positions_result* result) {
  static const char* const call = "posetree_poses";
  posetree_poses_request q;
  posetree_poses_request_init(&q);
  posetree_positions_result r;
  posetree_positions_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status) ||
      !check_array(q.frames, q.frame_count, call, "frames", status))
    return status;
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          const auto frames = struct_vector<pr::FrameRef>(b, q.frames, q.frame_count);
          return Body{pr::RequestBody::PosesRequest, pr::CreatePosesRequest(b, frames).Union()};
        },
        [&](const pr::Response& response) {
          const auto* positions = response.body_as_PosesResponse()->positions();
          r.fps = index->info.fps;
          const bool fits = fill(r.positions, r.position_capacity, positions->data(),
                                 positions->size(), r.position_count);
          write_struct(result, r);
          return fits ? POSETREE_OK
                      : too_small(call, "positions", r.position_count, r.position_capacity);
        });
  });
}

posetree_status posetree_clip(posetree_index* index, const posetree_clip_request* request,
                              posetree_positions_result* result) {
  static const char* const call = "posetree_clip";
  posetree_clip_request q;
  posetree_clip_request_init(&q);
  posetree_positions_result r;
  posetree_positions_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status)) return status;
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          return Body{pr::RequestBody::ClipRequest,
                      pr::CreateClipRequest(b, q.clip, q.start, q.count).Union()};
        },
        [&](const pr::Response& response) {
          const auto* clip = response.body_as_ClipResponse();
          const auto* positions = clip->positions();
          r.fps = clip->fps();
          const bool fits = fill(r.positions, r.position_capacity, positions->data(),
                                 positions->size(), r.position_count);
          write_struct(result, r);
          return fits ? POSETREE_OK
                      : too_small(call, "positions", r.position_count, r.position_capacity);
        });
  });
}

}  // extern "C"
