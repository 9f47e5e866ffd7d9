// One mapped index plus the tables that make queries cheap, built once at load (and at reload).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "posetree/core/result.h"
#include "posetree/daemon/served_tree.h"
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

// Consecutive frames [start, end) of one clip, library numbering: a segment of a region.
struct FrameSpan {
  std::int64_t start = 0;
  std::int64_t end = 0;
  std::int32_t clip = 0;
};

// Every node's frames of one level >= 1 as segments in frame order (runs of its level-0
// exemplars that touch merged), so a region of one node is a copy, not a sort over the library.
struct NodeSpans {
  std::vector<std::int64_t> begin;  // per node, into spans; one more at the end
  std::vector<FrameSpan> spans;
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
  // The file's header and section table (each section's checksum), as mapped.
  const MappedIndex& mapped() const { return *mapped_; }
  std::int64_t frame_count() const { return view_.frame_count(); }
  std::int32_t exemplar_count() const { return static_cast<std::int32_t>(view_.exemplar_count()); }
  std::int32_t clip_count() const { return static_cast<std::int32_t>(view_.clips().size()); }
  std::string build_id() const { return build_id_; }
  double fps() const { return fps_; }

  // The clip that holds library frame `frame` (a table, 4 bytes a frame: KNN asks per candidate).
  std::int32_t clip_of(std::int64_t frame) const { return frame_clip_[frame]; }
  std::int64_t first_frame(std::int32_t clip) const { return view_.clips()[clip].first_frame; }
  // Frame f's place in the codes' 8-bit copy (empty when the index has no copy).
  const std::vector<std::uint32_t>& quantized_positions() const { return quantized_position_; }
  // The 8-bit copy as KNN reads it (null when the index has none): copied at load onto huge
  // pages where the kernel grants them, since a filter's scattered pieces would otherwise miss
  // the TLB at nearly every piece; the file's own mapping where it does not.
  const QuantizedCodesView* quantized_codes() const {
    return quantized_.codes != nullptr ? &quantized_ : nullptr;
  }

  // Levels: 0 holds the frames' exemplars, level_count() - 1 is the top.
  int level_count() const { return static_cast<int>(view_.levels().size()) + 1; }
  std::int64_t level_size(int level) const {
    return level == 0 ? view_.exemplar_count() : view_.levels()[level - 1].count;
  }
  std::int64_t level_exemplar_frame(int level, std::int64_t node) const {
    return level == 0 ? view_.exemplar_frame(static_cast<std::int32_t>(node))
                      : view_.levels()[level - 1].exemplars[node];
  }
  // Members that `node` of `level` owns on the level below (0 on level 0), and frames below it.
  std::int64_t members_of(int level, std::int64_t node) const {
    return level == 0 ? 0 : view_.levels()[level - 1].member_count(node);
  }
  std::int64_t frames_below(int level, std::int64_t node) const {
    return frames_below_[level][node];
  }
  // Level 0's exemplars below `node` of `level` (on level 0: itself):
  // level0_order()[range.first .. range.second).
  const std::vector<std::int32_t>& level0_order() const { return level0_order_; }
  std::pair<std::int32_t, std::int32_t> level0_range(int level, std::int32_t node) const {
    return level0_range_[level][node];
  }

  // The segments of `node` of `level` >= 1, in frame order: spans[begin[node] .. begin[node + 1]).
  const NodeSpans& node_spans(int level) const { return node_spans_[level - 1]; }

  // Tree 0 is the top tree; tree 1 + group_base(k) + j the tree of exemplar j of level k >= 1.
  const ServedTree& top_tree() const { return trees_[0]; }
  const ServedTree& group_tree(int level, std::int32_t node) const {
    return trees_[1 + group_base_[level] + node];
  }
  int max_tree_nodes() const { return max_tree_nodes_; }
  int max_tree_leaves() const { return max_tree_leaves_; }

  // Cluster runs grouped by exemplar, each group in frame order.
  const std::vector<ClusterRun>& runs() const { return runs_; }
  std::int64_t runs_begin(std::int32_t exemplar) const { return run_offsets_[exemplar]; }
  std::int64_t runs_end(std::int32_t exemplar) const { return run_offsets_[exemplar + 1]; }
  // The same runs in frame order (a copy, so a region's runs are read in memory order).
  const std::vector<ClusterRun>& runs_by_frame() const { return runs_by_frame_; }
  // Run r's place in that order.
  std::int64_t frame_rank(std::int64_t run) const { return frame_rank_[run]; }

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
  std::vector<ServedTree> trees_;
  std::vector<std::int64_t> group_base_;  // per level, its groups' first tree minus 1
  int max_tree_nodes_ = 0, max_tree_leaves_ = 0;
  std::vector<std::vector<std::int64_t>> frames_below_;  // per level, per exemplar
  std::vector<std::int32_t> level0_order_;
  std::vector<std::vector<std::pair<std::int32_t, std::int32_t>>> level0_range_;
  std::vector<ClusterRun> runs_;
  std::vector<std::int64_t> run_offsets_;
  std::vector<ClusterRun> runs_by_frame_;
  std::vector<std::int64_t> frame_rank_;
  std::vector<NodeSpans> node_spans_;  // levels 1..T
  std::optional<encoder::EncoderModel<float>> encoder_;
  std::vector<std::int32_t> frame_clip_;
  std::vector<std::uint32_t> quantized_position_;
  struct PageRelease {
    std::size_t bytes;  // no initializer: one would keep the deleter from being defaulted here
    void operator()(void* pages) const;
  };
  std::unique_ptr<void, PageRelease> quantized_pages_;  // the copy's huge pages, if granted
  QuantizedCodesView quantized_{};
};

}  // namespace posetree::daemon
