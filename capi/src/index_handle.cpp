// posetree_open and close, what the index holds (Info and Tree, answered at open), the calling
// thread's message, and the slots that let many threads query one handle.
#include "index_handle.h"

#include <cstdio>
#include <exception>
#include <functional>
#include <new>
#include <thread>
#include <tuple>

namespace posetree::capi {

namespace {
thread_local char t_message[512] = "";
}  // namespace

posetree_status fail(posetree_status status, const char* format, ...) {
  std::va_list args;
  va_start(args, format);
  std::vsnprintf(t_message, sizeof t_message, format, args);
  va_end(args);
  return status;
}

Slot& acquire_slot(posetree_index& index, std::unique_lock<std::mutex>& lock) {
  // Each thread starts at its own slot, so that threads up to the slot count rarely meet.
  thread_local std::size_t hint = std::hash<std::thread::id>{}(std::this_thread::get_id());
  const std::size_t n = index.slot_count;
  for (std::size_t i = 0; i < n; ++i) {
    Slot& slot = index.slots[(hint + i) % n];
    std::unique_lock<std::mutex> attempt(slot.mutex, std::try_to_lock);
    if (attempt.owns_lock()) {
      lock = std::move(attempt);
      return slot;
    }
  }
  Slot& slot = index.slots[hint % n];
  lock = std::unique_lock<std::mutex>(slot.mutex);
  return slot;
}

posetree_status checked_response(const daemon::HandledRequest& handled,
                                 const pr::Response*& response) {
  response = fb::GetRoot<pr::Response>(handled.data);  // built by the handler: trusted
  if (response->status() == pr::StatusCode::Ok) return POSETREE_OK;
  const auto* message = response->message();
  return fail(static_cast<posetree_status>(response->status()), "%s",
              message ? message->c_str() : "the handler gave no message");
}

posetree_status too_small(const char* call, const char* field, std::size_t needed,
                          std::size_t capacity) {
  return fail(POSETREE_BUFFER_TOO_SMALL, "%s: %s needs %zu elements, the buffer has %zu", call,
              field, needed, capacity);
}

bool check_array(const void* data, std::size_t n, const char* call, const char* field,
                 posetree_status& status) {
  if (data != nullptr || n == 0) return true;
  status = fail(POSETREE_INVALID_ARGUMENT, "%s: %s is NULL with a count of %zu", call, field, n);
  return false;
}

namespace {

std::string text(const fb::String* s) {
  return s ? s->str() : std::string();
}

// Info and Tree through the handler, kept in the handle with C views of them.
posetree_status answer_once(posetree_index& index) {
  posetree_status status = run_request(
      index,
      [](fb::FlatBufferBuilder& b) {
        return Body{pr::RequestBody::InfoRequest, pr::CreateInfoRequest(b).Union()};
      },
      [&](const pr::Response& response) {
        const auto* info = response.body_as_InfoResponse();
        index.build_id = text(info->build_id());
        index.metadata_json = text(info->metadata_json());
        index.limits_json = text(info->limits_json());
        if (info->clips()) {
          for (const pr::ClipInfo* c : *info->clips()) {
            index.clip_names.push_back(text(c->name()));
            index.clip_sources.push_back(text(c->source()));
            index.clip_first_frames.push_back(c->first_frame());
            index.clip_frame_counts.push_back(c->frame_count());
            index.clip_mirrored.push_back(c->mirrored() ? 1 : 0);
            index.clip_mirror.push_back(c->mirror());
            std::vector<std::string>& tags = index.clip_tags.emplace_back();
            if (c->tags())
              for (const fb::String* t : *c->tags()) tags.push_back(text(t));
          }
        }
        if (info->tags())
          for (const fb::String* t : *info->tags()) index.tags.push_back(text(t));
        for (const std::string& t : index.tags) index.tag_views.push_back(t.c_str());
        for (const auto& tags : index.clip_tags) {
          std::vector<const char*>& views = index.clip_tag_views.emplace_back();
          for (const std::string& t : tags) views.push_back(t.c_str());
        }
        posetree_info& out = index.info;
        posetree_info_init(&out);
        out.frame_count = info->frame_count();
        out.fps = info->fps();
        out.exemplar_count = info->exemplar_count();
        out.clip_count = static_cast<std::uint32_t>(index.clip_names.size());
        out.code_dimension = info->code_dimension();
        out.window_frames = info->window_frames();
        out.has_codes = info->has_codes() ? 1 : 0;
        out.protocol_version = info->protocol_version();
        out.build_id = index.build_id.c_str();
        out.metadata_json = index.metadata_json.c_str();
        out.limits_json = index.limits_json.c_str();
        out.tags = index.tag_views.data();
        out.tag_count = index.tag_views.size();
        return POSETREE_OK;
      });
  if (status != POSETREE_OK) return status;
  return run_request(
      index,
      [](fb::FlatBufferBuilder& b) {
        return Body{pr::RequestBody::TreeRequest, pr::CreateTreeRequest(b).Union()};
      },
      [&](const pr::Response& response) {
        const auto* tree = response.body_as_TreeResponse();
        for (const pr::Edge* e : *tree->edges()) {
          index.tree_edges.push_back(e->a());
          index.tree_edges.push_back(e->b());
        }
        for (const pr::FrameRef* f : *tree->leaf_exemplars())
          index.tree_leaves.push_back(posetree_frame_ref{f->clip(), f->frame()});
        for (const pr::Point* p : *tree->layout()) {
          index.tree_layout.push_back(p->x());
          index.tree_layout.push_back(p->y());
        }
        index.tree_parent.assign(tree->parent()->begin(), tree->parent()->end());
        posetree_tree& out = index.tree;
        posetree_tree_init(&out);
        out.leaf_count = tree->leaf_count();
        out.node_count = tree->node_count();
        out.edge_count = tree->edges()->size();
        out.root = tree->root();
        out.edges = index.tree_edges.data();
        out.leaf_exemplars = index.tree_leaves.data();
        out.layout = index.tree_layout.data();
        out.parent = index.tree_parent.data();
        return POSETREE_OK;
      });
}

}  // namespace
}  // namespace posetree::capi

using namespace posetree::capi;

extern "C" {

const char* posetree_last_message(void) {
  return t_message;
}

const char* posetree_status_name(posetree_status status) {
  switch (status) {
    case POSETREE_OK:
      return "ok";
    case POSETREE_MALFORMED:
      return "malformed";
    case POSETREE_OVERSIZED:
      return "oversized";
    case POSETREE_UNKNOWN_REQUEST:
      return "unknown request";
    case POSETREE_OUT_OF_RANGE:
      return "out of range";
    case POSETREE_INVALID_ARGUMENT:
      return "invalid argument";
    case POSETREE_UNAVAILABLE:
      return "unavailable";
    case POSETREE_INTERNAL:
      return "internal";
    case POSETREE_BUSY:
      return "busy";
    case POSETREE_BAD_INDEX:
      return "bad index";
    case POSETREE_BUFFER_TOO_SMALL:
      return "buffer too small";
    case POSETREE_INVALID_HANDLE:
      return "invalid handle";
  }
  return "unknown status";
}

uint32_t posetree_api_version(void) {
  return POSETREE_API_VERSION;
}

void posetree_open_options_init(posetree_open_options* options) {
  *options = posetree_open_options{};
  options->struct_size = sizeof *options;
}

posetree_status posetree_open(const char* path, const posetree_open_options* options,
                              posetree_index** out) {
  if (out == nullptr || path == nullptr)
    return fail(POSETREE_INVALID_ARGUMENT, "posetree_open: path and out must not be NULL");
  *out = nullptr;
  posetree_open_options opened;
  posetree_open_options_init(&opened);
  posetree_status status = POSETREE_OK;
  if (options != nullptr && !read_struct(options, opened, "posetree_open options", status))
    return status;
  try {
    auto loaded = posetree::daemon::ServedIndex::load(path);
    if (!loaded) return fail(POSETREE_BAD_INDEX, "%s", loaded.error().message.c_str());
    auto index = std::make_unique<posetree_index>();
    index->served = std::move(loaded.value());
    std::size_t slots = opened.max_concurrent_queries;
    if (slots == 0) slots = std::max(1u, std::thread::hardware_concurrency());
    index->slots = std::make_unique<Slot[]>(slots);
    index->slot_count = slots;
    status = answer_once(*index);
    if (status != POSETREE_OK) return status;
    *out = index.release();
    return POSETREE_OK;
  } catch (const std::bad_alloc&) {
    return fail(POSETREE_INTERNAL, "posetree_open: out of memory opening %s", path);
  } catch (const std::exception& e) {
    return fail(POSETREE_INTERNAL, "posetree_open: %s", e.what());
  }
}

void posetree_close(posetree_index* index) {
  delete index;
}

void posetree_info_init(posetree_info* info) {
  *info = posetree_info{};
  info->struct_size = sizeof *info;
}

posetree_status posetree_get_info(const posetree_index* index, posetree_info* out) {
  if (index == nullptr) return fail(POSETREE_INVALID_HANDLE, "posetree_get_info: NULL handle");
  posetree_info info = index->info;
  posetree_status status = POSETREE_OK;
  if (!read_struct(out, info, "posetree_get_info out", status)) return status;
  info = index->info;
  info.struct_size = out->struct_size;
  write_struct(out, info);
  return POSETREE_OK;
}

void posetree_clip_info_init(posetree_clip_info* info) {
  *info = posetree_clip_info{};
  info->struct_size = sizeof *info;
}

posetree_status posetree_get_clip_info(const posetree_index* index, uint32_t clip,
                                       posetree_clip_info* out) {
  if (index == nullptr) return fail(POSETREE_INVALID_HANDLE, "posetree_get_clip_info: NULL handle");
  posetree_clip_info info;
  posetree_clip_info_init(&info);
  posetree_status status = POSETREE_OK;
  if (!read_struct(out, info, "posetree_get_clip_info out", status)) return status;
  if (clip >= index->clip_names.size())
    return fail(POSETREE_OUT_OF_RANGE, "clip %u: the index has %zu clips", clip,
                index->clip_names.size());
  info.name = index->clip_names[clip].c_str();
  info.source = index->clip_sources[clip].c_str();
  info.first_frame = index->clip_first_frames[clip];
  info.frame_count = index->clip_frame_counts[clip];
  info.tags = index->clip_tag_views[clip].data();
  info.tag_count = index->clip_tag_views[clip].size();
  info.mirrored = index->clip_mirrored[clip];
  info.mirror_clip = index->clip_mirror[clip];
  write_struct(out, info);
  return POSETREE_OK;
}

void posetree_tree_init(posetree_tree* tree) {
  *tree = posetree_tree{};
  tree->struct_size = sizeof *tree;
}

void posetree_tree_request_init(posetree_tree_request* request) {
  *request = posetree_tree_request{};
  request->struct_size = sizeof *request;
}

posetree_status posetree_get_tree(const posetree_index* index, const posetree_tree_request* request,
                                  posetree_tree* out) {
  if (index == nullptr) return fail(POSETREE_INVALID_HANDLE, "posetree_get_tree: NULL handle");
  posetree_tree_request which;
  posetree_tree_request_init(&which);
  posetree_tree tree = index->tree;
  posetree_status status = POSETREE_OK;
  if ((request != nullptr && !read_struct(request, which, "posetree_get_tree request", status)) ||
      !read_struct(out, tree, "posetree_get_tree out", status))
    return status;
  tree = index->tree;
  tree.struct_size = out->struct_size;
  write_struct(out, tree);
  return POSETREE_OK;
}

void posetree_filter_init(posetree_filter* filter) {
  *filter = posetree_filter{};
  filter->struct_size = sizeof *filter;
}

}  // extern "C"

namespace posetree::capi {

bool read_filter(const posetree_filter* filter, posetree_filter& out, const char* call,
                 posetree_status& status) {
  posetree_filter_init(&out);
  if (filter == nullptr) return true;
  if (!read_struct(filter, out, call, status) ||
      !check_array(out.include_tags, out.include_tag_count, call, "filter.include_tags", status) ||
      !check_array(out.exclude_tags, out.exclude_tag_count, call, "filter.exclude_tags", status) ||
      !check_array(out.excluded_ranges, out.excluded_range_count, call, "filter.excluded_ranges",
                   status))
    return false;
  if (out.mirroring > POSETREE_MIRRORING_MIRRORED) {
    status = fail(POSETREE_INVALID_ARGUMENT, "%s: filter.mirroring %u is not a posetree_mirroring",
                  call, out.mirroring);
    return false;
  }
  for (const auto& [tags, count, field] :
       {std::make_tuple(out.include_tags, out.include_tag_count, "include_tags"),
        std::make_tuple(out.exclude_tags, out.exclude_tag_count, "exclude_tags")}) {
    for (std::size_t i = 0; i < count; ++i) {
      if (tags[i] == nullptr) {
        status = fail(POSETREE_INVALID_ARGUMENT, "%s: filter.%s[%zu] is NULL", call, field, i);
        return false;
      }
    }
  }
  return true;
}

fb::Offset<pr::Filter> filter_offset(fb::FlatBufferBuilder& b, const posetree_filter& f) {
  if (f.include_tag_count + f.exclude_tag_count + f.excluded_range_count == 0 &&
      f.mirroring == POSETREE_MIRRORING_BOTH)
    return 0;
  // Strings through the builder's scratch space: no allocation beyond the builder's own.
  const auto include =
      b.CreateVectorOfStrings(f.include_tags, f.include_tags + f.include_tag_count);
  const auto exclude =
      b.CreateVectorOfStrings(f.exclude_tags, f.exclude_tags + f.exclude_tag_count);
  static_assert(sizeof(posetree_frame_range) == sizeof(pr::FrameRange), "mirrors FrameRange");
  const auto ranges = b.CreateVectorOfStructs(
      reinterpret_cast<const pr::FrameRange*>(f.excluded_ranges), f.excluded_range_count);
  return pr::CreateFilter(b, include, exclude, ranges, static_cast<pr::Mirroring>(f.mirroring));
}

}  // namespace posetree::capi
