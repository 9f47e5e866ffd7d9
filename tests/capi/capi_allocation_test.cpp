// The C API's steady state allocates nothing: after one warm-up query per kind on a handle with
// one workspace, further queries make no heap allocation (a raw window's encoder pass aside, held
// to the daemon's 8). libposetree.so calls malloc through the dynamic linker, so this program
// interposes malloc and its kin (glibc's __libc_* underneath) and counts every call.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "posetree.h"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);

void* malloc(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** p, std::size_t alignment, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  *p = __libc_memalign(alignment, size);
  return *p ? 0 : 12;  // ENOMEM
}
void free(void* p) {
  __libc_free(p);
}
}

namespace {

int failures = 0;

void expect(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "FAILED: %s (%s)\n", what.c_str(), posetree_last_message());
    ++failures;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s INDEX\n", argv[0]);
    return 2;
  }
  posetree_open_options options;
  posetree_open_options_init(&options);
  options.max_concurrent_queries = 1;  // one workspace, so the warm-up warms it
  posetree_index* index = nullptr;
  if (posetree_open(argv[1], &options, &index) != POSETREE_OK) {
    std::fprintf(stderr, "%s\n", posetree_last_message());
    return 2;
  }
  posetree_info info;
  posetree_info_init(&info);
  posetree_get_info(index, &info);
  posetree_tree tree;
  posetree_tree_init(&tree);
  posetree_get_tree(index, nullptr, &tree);
  // The longest clip holds the KNN queries' frames and the raw windows.
  std::uint32_t longest = 0, longest_frames = 0;
  for (std::uint32_t c = 0; c < info.clip_count; ++c) {
    posetree_clip_info clip;
    posetree_clip_info_init(&clip);
    posetree_get_clip_info(index, c, &clip);
    if (clip.frame_count > longest_frames) longest = c, longest_frames = clip.frame_count;
  }
  if (longest_frames < 100 || info.window_frames > 100) {
    std::fprintf(stderr, "%s: needs a clip of 100 frames or more\n", argv[1]);
    return 2;
  }
  // Every buffer is the caller's, made before counting.
  std::vector<posetree_match> matches(30);
  std::vector<float> code(info.code_dimension);
  std::vector<std::uint16_t> counts(info.exemplar_count);
  std::vector<posetree_segment> segments(100000);
  std::vector<std::int32_t> exemplars(info.exemplar_count);
  std::vector<float> positions(100 * 48);
  std::vector<float> window(info.window_frames * 48);

  const auto run = [&](const std::string& kind, std::uint32_t i) -> bool {
    posetree_knn_result knn_out;
    posetree_knn_result_init(&knn_out);
    knn_out.matches = matches.data();
    knn_out.match_capacity = matches.size();
    knn_out.query_code = code.data();
    knn_out.query_code_capacity = code.size();
    posetree_knn_request knn;
    posetree_knn_request_init(&knn);
    knn.k = 30;
    knn.frame = {longest, (i * 7u) % 50u};
    if (kind == "knn") return posetree_knn(index, &knn, &knn_out) == POSETREE_OK;
    if (kind == "knn-exact") {
      knn.exact = 1;
      return posetree_knn(index, &knn, &knn_out) == POSETREE_OK;
    }
    if (kind == "knn-region") {
      knn.scope = POSETREE_SCOPE_REGION;
      knn.region_nodes = &tree.root;
      knn.region_node_count = 1;
      return posetree_knn(index, &knn, &knn_out) == POSETREE_OK;
    }
    if (kind == "knn-code") {
      knn.query = POSETREE_KNN_CODE;
      knn.code = code.data();
      knn.code_count = code.size();
      return posetree_knn(index, &knn, &knn_out) == POSETREE_OK;
    }
    if (kind == "knn-window") {
      posetree_clip_request cq;
      posetree_clip_request_init(&cq);
      cq.clip = longest;
      cq.start = i % 30;
      cq.count = info.window_frames;
      posetree_positions_result pr;
      posetree_positions_result_init(&pr);
      pr.positions = window.data();
      pr.position_capacity = window.size();
      if (posetree_clip(index, &cq, &pr) != POSETREE_OK) return false;
      knn.query = POSETREE_KNN_WINDOW;
      knn.window = window.data();
      knn.window_frames = info.window_frames;
      return posetree_knn(index, &knn, &knn_out) == POSETREE_OK;
    }
    if (kind == "center") {
      posetree_center_request q;
      posetree_center_request_init(&q);
      q.exemplar = static_cast<std::int32_t>(i % info.exemplar_count);
      posetree_center_result r;
      posetree_center_result_init(&r);
      r.edge_counts = counts.data();
      r.edge_count_capacity = counts.size();
      return posetree_center_view(index, &q, &r) == POSETREE_OK;
    }
    if (kind == "region") {
      const std::int32_t node = static_cast<std::int32_t>((i * 31u) % tree.node_count);
      posetree_region_request q;
      posetree_region_request_init(&q);
      q.nodes = &node;
      q.node_count = 1;
      posetree_region_result r;
      posetree_region_result_init(&r);
      r.segments = segments.data();
      r.segment_capacity = segments.size();
      r.exemplars = exemplars.data();
      r.exemplar_capacity = exemplars.size();
      return posetree_region(index, &q, &r) == POSETREE_OK;
    }
    if (kind == "poses" || kind == "clip") {
      posetree_positions_result r;
      posetree_positions_result_init(&r);
      r.positions = positions.data();
      r.position_capacity = positions.size();
      if (kind == "clip") {
        posetree_clip_request q;
        posetree_clip_request_init(&q);
        q.clip = i % info.clip_count;
        q.count = 30;
        return posetree_clip(index, &q, &r) == POSETREE_OK;
      }
      const posetree_frame_ref frames[2] = {{longest, i % 50}, {i % info.clip_count, 3}};
      posetree_poses_request q;
      posetree_poses_request_init(&q);
      q.frames = frames;
      q.frame_count = 2;
      return posetree_poses(index, &q, &r) == POSETREE_OK;
    }
    if (kind == "tree" || kind == "info") {
      return (kind == "tree" ? posetree_get_tree(index, nullptr, &tree)
                             : posetree_get_info(index, &info)) == POSETREE_OK;
    }
    if (kind == "error") {
      posetree_center_request q;
      posetree_center_request_init(&q);
      q.exemplar = -5;
      posetree_center_result r;
      posetree_center_result_init(&r);
      return posetree_center_view(index, &q, &r) == POSETREE_OUT_OF_RANGE;
    }
    return false;
  };
  const char* kinds[] = {"info",       "tree",     "center",     "region", "knn",  "knn-exact",
                         "knn-region", "knn-code", "knn-window", "poses",  "clip", "error"};
  for (const char* kind : kinds) expect(run(kind, 0), std::string(kind) + " warm-up");
  int checked = 0;
  for (std::uint32_t i = 1; i < 20; ++i) {
    for (const std::string kind : kinds) {
      const std::uint64_t before = g_allocations.load();
      const bool ok = run(kind, i);
      const std::uint64_t made = g_allocations.load() - before;
      expect(ok, kind + " " + std::to_string(i));
      const std::uint64_t allowed = kind == "knn-window" ? 8 : 0;
      expect(made <= allowed, kind + " query " + std::to_string(i) + " allocated " +
                                  std::to_string(made) + " times");
      ++checked;
    }
  }
  posetree_close(index);
  std::printf("%d queries checked, %d failures\n", checked, failures);
  return failures == 0 ? 0 : 1;
}
