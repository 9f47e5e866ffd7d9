// posetree_knn and posetree_recluster: one request each through the daemon's handler, the reply
// copied into the caller's buffers.
#include "index_handle.h"

using namespace posetree::capi;

namespace {

// The KnnRequest's query: a frame, a code or a raw window.
bool knn_query(fb::FlatBufferBuilder& b, const posetree_knn_request& q, pr::KnnQuery& type,
               fb::Offset<void>& query) {
  switch (q.query) {
    case POSETREE_KNN_FRAME: {
      const pr::FrameRef frame(q.frame.clip, q.frame.frame);
      type = pr::KnnQuery::FrameQuery;
      query = pr::CreateFrameQuery(b, &frame).Union();
      return true;
    }
    case POSETREE_KNN_CODE:
      type = pr::KnnQuery::CodeQuery;
      query = pr::CreateCodeQuery(b, array_vector(b, q.code, q.code_count)).Union();
      return true;
    case POSETREE_KNN_WINDOW:
      type = pr::KnnQuery::WindowQuery;
      query =
          pr::CreateWindowQuery(b, array_vector(b, q.window, q.window_frames * 48), q.window_fps)
              .Union();
      return true;
  }
  return false;
}

// Each match's mirrored flag into the caller's array, where it gave one (as many as the matches
// that fit); the reply has the flags only where the index has mirrors.
void copy_mirrored_flags(const fb::Vector<std::uint8_t>* flags, const posetree_knn_result& r) {
  if (r.mirrored == nullptr) return;
  const std::size_t n = std::min(r.match_count, r.match_capacity);
  for (std::size_t i = 0; i < n; ++i)
    r.mirrored[i] = flags != nullptr && i < flags->size() && flags->Get(i) != 0 ? 1 : 0;
}

}  // namespace

extern "C" {

void posetree_knn_request_init(posetree_knn_request* request) {
  *request = posetree_knn_request{};
  request->struct_size = sizeof *request;
  request->k = 10;
  request->window_fps = 30.0f;
  request->min_gap = -1;
}

void posetree_knn_result_init(posetree_knn_result* result) {
  *result = posetree_knn_result{};
  result->struct_size = sizeof *result;
}

posetree_status posetree_knn(posetree_index* index, const posetree_knn_request* request,
                             posetree_knn_result* result) {
  static const char* const call = "posetree_knn";
  posetree_knn_request q;
  posetree_knn_request_init(&q);
  posetree_knn_result r;
  posetree_knn_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status) ||
      !check_array(q.code, q.query == POSETREE_KNN_CODE ? q.code_count : 0, call, "code", status) ||
      !check_array(q.window, q.query == POSETREE_KNN_WINDOW ? q.window_frames : 0, call, "window",
                   status) ||
      !check_array(q.region_nodes, q.region_node_count, call, "region_nodes", status) ||
      !check_array(q.motions, q.motion_count, call, "motions", status))
    return status;
  posetree_filter filter;
  if (!read_filter(q.filter, filter, call, status)) return status;
  if (q.query > POSETREE_KNN_WINDOW)
    return fail(POSETREE_INVALID_ARGUMENT, "%s: query %u is not a posetree_knn_query", call,
                q.query);
  if (q.scope > POSETREE_SCOPE_MOTIONS)
    return fail(POSETREE_INVALID_ARGUMENT, "%s: scope %u is not a posetree_scope", call, q.scope);
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          pr::KnnQuery type = pr::KnnQuery::NONE;
          fb::Offset<void> query;
          knn_query(b, q, type, query);
          const auto nodes = array_vector(b, q.region_nodes, q.region_node_count);
          const auto motions = struct_vector<pr::FrameRef>(b, q.motions, q.motion_count);
          const auto allowed = filter_offset(b, filter);
          return Body{
              pr::RequestBody::KnnRequest,
              pr::CreateKnnRequest(b, type, query, q.k, static_cast<pr::Scope>(q.scope), nodes,
                                   motions, q.min_gap, q.exact != 0, nullptr, allowed)
                  .Union()};
        },
        [&](const pr::Response& response) {
          static_assert(sizeof(posetree_match) == sizeof(pr::Match), "mirrors Match");
          const auto* knn = response.body_as_KnnResponse();
          const auto* matches = knn->matches();
          const auto* code = knn->query_code();
          r.candidates = knn->candidates();
          const bool matches_fit =
              fill(r.matches, r.match_capacity, matches->data(), matches->size(), r.match_count);
          copy_mirrored_flags(knn->mirrored(), r);
          // The query's code is optional: no buffer is no error.
          const bool code_fits =
              fill(r.query_code, r.query_code_capacity, code ? code->data() : nullptr,
                   code ? code->size() : 0, r.query_code_count) ||
              r.query_code == nullptr;
          write_struct(result, r);
          if (!matches_fit) return too_small(call, "matches", r.match_count, r.match_capacity);
          if (!code_fits)
            return too_small(call, "query_code", r.query_code_count, r.query_code_capacity);
          return POSETREE_OK;
        });
  });
}

void posetree_recluster_request_init(posetree_recluster_request* request) {
  *request = posetree_recluster_request{};
  request->struct_size = sizeof *request;
  request->preference_factor = 1.0;
  request->min_length = 1;
  request->damping = 0.5;
  request->max_iter = 200;
  request->convergence_iter = 15;
}

void posetree_recluster_result_init(posetree_recluster_result* result) {
  *result = posetree_recluster_result{};
  result->struct_size = sizeof *result;
}

posetree_status posetree_recluster(posetree_index* index, const posetree_recluster_request* request,
                                   posetree_recluster_result* result) {
  static const char* const call = "posetree_recluster";
  posetree_recluster_request q;
  posetree_recluster_request_init(&q);
  posetree_recluster_result r;
  posetree_recluster_result_init(&r);
  posetree_status status = POSETREE_OK;
  if (!read_call(index, request, q, result, r, call, status) ||
      !check_array(q.motions, q.motion_count, call, "motions", status) ||
      !check_array(q.region_nodes, q.region_node_count, call, "region_nodes", status))
    return status;
  posetree_filter filter;
  if (!read_filter(q.filter, filter, call, status)) return status;
  return guarded(call, [&] {
    return run_request(
        *index,
        [&](fb::FlatBufferBuilder& b) {
          const auto motions = struct_vector<pr::FrameRef>(b, q.motions, q.motion_count);
          const auto nodes = array_vector(b, q.region_nodes, q.region_node_count);
          const auto allowed = filter_offset(b, filter);
          const flatbuffers::Optional<double> preference =
              q.has_preference ? flatbuffers::Optional<double>(q.preference) : flatbuffers::nullopt;
          return Body{pr::RequestBody::ReclusterRequest,
                      pr::CreateReclusterRequest(b, motions, nodes, q.min_length,
                                                 q.preference_factor, preference, q.damping,
                                                 q.max_iter, q.convergence_iter, nullptr, allowed)
                          .Union()};
        },
        [&](const pr::Response& response) {
          const auto* rc = response.body_as_ReclusterResponse();
          const auto* motions = rc->motions();
          const auto* labels = rc->labels();
          const auto* clusters = rc->clusters();
          r.preference = rc->preference();
          r.iterations = rc->iterations();
          r.converged = rc->converged() ? 1 : 0;
          const bool motions_fit =
              fill(r.motions, r.motion_capacity, motions->data(), motions->size(), r.motion_count);
          std::size_t label_count = 0;
          fill(r.labels, r.motion_capacity, labels->data(), labels->size(), label_count);
          r.cluster_count = clusters->size();
          if (r.cluster_exemplars != nullptr) {
            const std::size_t n = std::min(r.cluster_count, r.cluster_capacity);
            for (std::size_t c = 0; c < n; ++c)
              r.cluster_exemplars[c] = clusters->Get(static_cast<fb::uoffset_t>(c))->exemplar();
          }
          write_struct(result, r);
          if (!motions_fit) return too_small(call, "motions", r.motion_count, r.motion_capacity);
          if (r.cluster_count > r.cluster_capacity)
            return too_small(call, "cluster_exemplars", r.cluster_count, r.cluster_capacity);
          return POSETREE_OK;
        },
        q.timeout_ms);
  });
}

}  // extern "C"
