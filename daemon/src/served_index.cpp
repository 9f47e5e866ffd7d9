#include "posetree/daemon/served_index.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include <nlohmann/json.hpp>

#include "posetree/core/tree_layout.h"
#include "posetree/encoder/model_file.h"

namespace posetree::daemon {
namespace {

// Parent of every node with the tree hung from `root`, and the leaves in depth-first order with
// each node's range in it, so that "the leaves below a node" is one contiguous slice.
void hang_tree(const UnrootedTree& tree, int root, std::vector<int>& parent,
               std::vector<std::int32_t>& order, std::vector<std::int32_t>& begin,
               std::vector<std::int32_t>& end) {
  const std::vector<std::vector<int>> adjacency = tree.adjacency();
  const auto n = static_cast<std::size_t>(tree.node_count);
  parent.assign(n, -1);
  begin.assign(n, 0);
  end.assign(n, 0);
  order.clear();
  std::vector<std::pair<int, std::size_t>> stack = {{root, 0}};  // node, next neighbour
  begin[root] = 0;
  if (root < tree.leaf_count) order.push_back(root);
  while (!stack.empty()) {
    auto& [node, next] = stack.back();
    if (next < adjacency[node].size()) {
      const int child = adjacency[node][next++];
      if (child == parent[node]) continue;
      parent[child] = node;
      begin[child] = static_cast<std::int32_t>(order.size());
      if (child < tree.leaf_count && child != root) order.push_back(child);
      stack.emplace_back(child, 0);
    } else {
      end[node] = static_cast<std::int32_t>(order.size());
      stack.pop_back();
    }
  }
}

}  // namespace

Result<std::shared_ptr<const ServedIndex>> ServedIndex::load(const std::string& path) {
  Result<MappedIndex> mapped = MappedIndex::open(path, /*deep=*/true);
  if (!mapped) return mapped.error();
  static std::atomic<std::uint64_t> loads{0};
  std::shared_ptr<ServedIndex> s(new ServedIndex());
  s->path_ = path;
  s->load_id_ = ++loads;
  s->mapped_.emplace(std::move(mapped.value()));
  Result<IndexView> view = IndexView::from(*s->mapped_);
  if (!view) return view.error();
  s->view_ = std::move(view.value());
  const IndexView& v = s->view_;
  if (v.frame_count() > INT32_MAX || v.clips().size() > INT32_MAX)
    return Error{path + ": more than 2^31 frames or clips; this daemon numbers them in 32 bits"};

  const auto meta = nlohmann::json::parse(v.metadata_json(), nullptr, /*allow_exceptions=*/false);
  if (meta.is_object()) {
    if (meta.contains("build_id") && meta["build_id"].is_string())
      s->build_id_ = meta["build_id"].get<std::string>();
  }
  if (!v.clips().empty()) s->fps_ = v.clips().front().fps;

  const UnrootedTree& tree = v.tree();
  s->root_ = tree.node_count > tree.leaf_count ? tree.leaf_count : 0;
  if (tree.node_count > 0)
    hang_tree(tree, s->root_, s->parent_, s->leaf_order_, s->leaf_begin_, s->leaf_end_);
  const std::vector<Point2> points = equal_angle_layout(tree);
  s->layout_.reserve(2 * points.size());
  for (const Point2& p : points) {
    s->layout_.push_back(static_cast<float>(p.x));
    s->layout_.push_back(static_cast<float>(p.y));
  }

  // Runs in frame order, then grouped by exemplar (stable, so each group stays in frame order).
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(v.clips().size()); ++c) {
    const ClipView& clip = v.clips()[c];
    std::int64_t f = clip.first_frame;
    const std::int64_t last = clip.first_frame + clip.frame_count;
    while (f < last) {
      const std::int32_t e = v.cluster_of(f);
      std::int64_t g = f + 1;
      while (g < last && v.cluster_of(g) == e) ++g;
      s->runs_.push_back({f, g, c, e});
      f = g;
    }
  }
  std::stable_sort(s->runs_.begin(), s->runs_.end(), [](const ClusterRun& a, const ClusterRun& b) {
    return a.exemplar < b.exemplar;
  });
  s->run_offsets_.assign(static_cast<std::size_t>(v.exemplar_count()) + 1, 0);
  for (const ClusterRun& r : s->runs_) ++s->run_offsets_[static_cast<std::size_t>(r.exemplar) + 1];
  for (std::size_t e = 1; e < s->run_offsets_.size(); ++e)
    s->run_offsets_[e] += s->run_offsets_[e - 1];
  s->runs_in_frame_order_.resize(s->runs_.size());
  for (std::size_t r = 0; r < s->runs_.size(); ++r)
    s->runs_in_frame_order_[r] = static_cast<std::int64_t>(r);
  std::sort(s->runs_in_frame_order_.begin(), s->runs_in_frame_order_.end(),
            [&](std::int64_t a, std::int64_t b) { return s->runs_[a].start < s->runs_[b].start; });

  s->frame_clip_.resize(static_cast<std::size_t>(v.frame_count()));
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(v.clips().size()); ++c) {
    const ClipView& clip = v.clips()[c];
    std::fill_n(s->frame_clip_.begin() + clip.first_frame, clip.frame_count, c);
  }

  if (!v.encoder().empty()) {
    Result<encoder::EncoderModel<float>> model =
        encoder::deserialize_model(v.encoder(), path + ": encoder section");
    if (!model) return model.error();
    if (model.value().config.input_dim != kPoseFloats ||
        model.value().config.code_dim != kCodeDimension)
      return Error{path + ": the encoder's sizes do not match the index's poses and codes"};
    s->encoder_.emplace(std::move(model.value()));
  }
  return std::shared_ptr<const ServedIndex>(std::move(s));
}

}  // namespace posetree::daemon
