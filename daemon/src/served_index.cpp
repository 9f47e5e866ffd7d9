#include "posetree/daemon/served_index.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>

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

FileDescriptor& FileDescriptor::operator=(FileDescriptor&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

FileDescriptor::~FileDescriptor() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::shared_ptr<const ServedIndex>> ServedIndex::load(const std::string& path) {
  // The descriptor names the very file that gets mapped (checked by inode), so a lease taken on
  // it protects the mapping; it stays open as long as the mapping.
  FileDescriptor fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return Error{path + ": cannot open: " + std::strerror(errno)};
  struct stat opened {};
  if (::fstat(fd.get(), &opened) != 0 || !S_ISREG(opened.st_mode))
    return Error{path + ": not a regular file"};
  Result<MappedIndex> mapped = MappedIndex::open(path, /*deep=*/true);
  if (!mapped) return mapped.error();
  struct stat now {};
  if (::stat(path.c_str(), &now) != 0 || now.st_ino != opened.st_ino ||
      now.st_dev != opened.st_dev || now.st_size != opened.st_size)
    return Error{path + ": the file was replaced while it was being loaded; reload again"};
  return build(path, std::move(mapped.value()), std::move(fd), {});
}

Result<std::shared_ptr<const ServedIndex>> ServedIndex::private_copy() const {
  if (fd_.get() < 0) return Error{path_ + ": no descriptor to copy the index from"};
  struct stat st {};
  if (::fstat(fd_.get(), &st) != 0) return Error{path_ + ": cannot stat"};
  std::vector<unsigned char> bytes(static_cast<std::size_t>(st.st_size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n =
        ::pread(fd_.get(), bytes.data() + done, bytes.size() - done, static_cast<off_t>(done));
    if (n <= 0) return Error{path_ + ": cannot read the index for a private copy"};
    done += static_cast<std::size_t>(n);
  }
  Result<MappedIndex> view =
      MappedIndex::view(bytes.data(), bytes.size(), path_ + " (private copy)", /*deep=*/true);
  if (!view) return view.error();
  return build(path_, std::move(view.value()), FileDescriptor(-1), std::move(bytes));
}

Result<std::shared_ptr<const ServedIndex>> ServedIndex::build(const std::string& path,
                                                              MappedIndex mapped, FileDescriptor fd,
                                                              std::vector<unsigned char> copy) {
  static std::atomic<std::uint64_t> loads{0};
  std::shared_ptr<ServedIndex> s(new ServedIndex());
  s->path_ = path;
  s->load_id_ = ++loads;
  s->fd_ = std::move(fd);
  s->copy_ = std::move(copy);  // a vector's move keeps its buffer, so the view stays valid
  s->mapped_.emplace(std::move(mapped));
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
  if (tree.node_count > 0) {
    hang_tree(tree, s->root_, s->parent_, s->leaf_order_, s->leaf_begin_, s->leaf_end_);
    s->preorder_ = tree_preorder(tree, s->root_);
  }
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
