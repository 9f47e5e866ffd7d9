// One mapped index plus the tables that make queries cheap, built once at load (and at reload).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/core/tree_preorder.h"
#include "posetree/encoder/model.h"
#include "posetree/format/index_contents.h"
#include "posetree/format/index_file.h"

namespace posetree::daemon {

// A maximal run of consecutive frames of one clip that share an exemplar.
struct ClusterRun {
  std::int64_t start = 0;  // first frame, library numbering
  std::int64_t end = 0;    // one past the last
  std::int32_t clip = 0;
  std::int32_t exemplar = 0;
};

// An open file descriptor, closed with its owner (closing the index's also ends its lease).
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd = -1) : fd_(fd) {}
  FileDescriptor(FileDescriptor&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  FileDescriptor& operator=(FileDescriptor&& o) noexcept;
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor();
  int get() const { return fd_; }

 private:
  int fd_;
};

class ServedIndex {
 public:
  // Maps `path` (deep check: every checksum), validates the contents and builds the tables.
  static Result<std::shared_ptr<const ServedIndex>> load(const std::string& path);
  // The same index from a copy in memory, read through the open descriptor: what the daemon
  // serves while the mapped file is being overwritten in place.
  Result<std::shared_ptr<const ServedIndex>> private_copy() const;
  // The open descriptor of the mapped file (-1 for a private copy), for a lease on it.
  int file_descriptor() const { return fd_.get(); }
  bool is_private_copy() const { return !copy_.empty(); }

  const std::string& path() const { return path_; }
  // Distinct for every load in this process (never 0), so per-load state can tell loads apart.
  std::uint64_t load_id() const { return load_id_; }
  const IndexView& view() const { return view_; }
  std::int64_t frame_count() const { return view_.frame_count(); }
  std::int32_t exemplar_count() const { return static_cast<std::int32_t>(view_.exemplar_count()); }
  std::int32_t clip_count() const { return static_cast<std::int32_t>(view_.clips().size()); }
  int node_count() const { return view_.tree().node_count; }
  std::string build_id() const { return build_id_; }
  double fps() const { return fps_; }

  // The clip that holds library frame `frame` (a table, 4 bytes a frame: KNN asks per candidate).
  std::int32_t clip_of(std::int64_t frame) const { return frame_clip_[frame]; }
  std::int64_t first_frame(std::int32_t clip) const { return view_.clips()[clip].first_frame; }

  // The tree hangs from `root()` for regions: an inner node stands for the leaves below it.
  int root() const { return root_; }
  const std::vector<int>& parent() const { return parent_; }
  // Leaves below `node` (itself if a leaf): leaf_order()[leaf_begin(node) .. leaf_end(node)).
  const std::vector<std::int32_t>& leaf_order() const { return leaf_order_; }
  std::int32_t leaf_begin(int node) const { return leaf_begin_[node]; }
  std::int32_t leaf_end(int node) const { return leaf_end_[node]; }
  const std::vector<float>& layout() const { return layout_; }  // x, y per node
  // The tree hung from root() in preorder, for CenterView's edge counts per request.
  const TreePreorder& preorder() const { return preorder_; }

  // Cluster runs grouped by exemplar, each group in frame order.
  const std::vector<ClusterRun>& runs() const { return runs_; }
  std::int64_t runs_begin(std::int32_t exemplar) const { return run_offsets_[exemplar]; }
  std::int64_t runs_end(std::int32_t exemplar) const { return run_offsets_[exemplar + 1]; }
  // The same runs in frame order (indices into runs()), for regions too large to sort.
  const std::vector<std::int64_t>& runs_in_frame_order() const { return runs_in_frame_order_; }

  // The encoder, when the index has one; window_frames() is its window (2 * context + 1).
  const encoder::EncoderModel<float>* encoder() const { return encoder_ ? &*encoder_ : nullptr; }
  int window_frames() const { return encoder_ ? encoder_->config.window() : 61; }

 private:
  ServedIndex() = default;
  static Result<std::shared_ptr<const ServedIndex>> build(const std::string& path,
                                                          MappedIndex mapped, FileDescriptor fd,
                                                          std::vector<unsigned char> copy);

  std::string path_;
  FileDescriptor fd_;
  std::vector<unsigned char> copy_;  // the private copy's bytes, which mapped_ then views
  std::uint64_t load_id_ = 0;
  std::optional<MappedIndex> mapped_;
  IndexView view_;
  std::string build_id_;
  double fps_ = 30;
  int root_ = 0;
  std::vector<int> parent_;
  std::vector<std::int32_t> leaf_order_, leaf_begin_, leaf_end_;
  std::vector<float> layout_;
  TreePreorder preorder_;
  std::vector<ClusterRun> runs_;
  std::vector<std::int64_t> run_offsets_;
  std::vector<std::int64_t> runs_in_frame_order_;
  std::optional<encoder::EncoderModel<float>> encoder_;
  std::vector<std::int32_t> frame_clip_;
};

}  // namespace posetree::daemon
