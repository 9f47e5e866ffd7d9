#include "posetree/daemon/served_index.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>

#include <nlohmann/json.hpp>

#include "node_spans.h"
#include "posetree/encoder/model_file.h"

namespace posetree::daemon {
namespace {

// Per level, its exemplars' frame counts (level 0: the frames of each cluster).
std::vector<std::vector<std::int64_t>> count_frames_below(const IndexView& v) {
  std::vector<std::vector<std::int64_t>> frames(v.levels().size() + 1);
  frames[0].assign(static_cast<std::size_t>(v.exemplar_count()), 0);
  for (std::int64_t f = 0; f < v.frame_count(); ++f) ++frames[0][v.cluster_of(f)];
  for (std::size_t k = 1; k < frames.size(); ++k) {
    const HierarchyLevelView& l = v.levels()[k - 1];
    frames[k].assign(static_cast<std::size_t>(l.count), 0);
    for (std::int64_t i = 0; i < l.below_count; ++i)
      frames[k][l.below_owner[i]] += frames[k - 1][i];
  }
  return frames;
}

// Level 0's exemplars ordered so that the ones below any exemplar of any level are one
// contiguous range of `order`, and that range per level and exemplar.
void order_level0(const IndexView& v, std::vector<std::int32_t>& order,
                  std::vector<std::vector<std::pair<std::int32_t, std::int32_t>>>& range) {
  const std::size_t levels = v.levels().size() + 1;
  // Top down: the top level in index order, then each level as its owners' members in turn.
  order.resize(
      static_cast<std::size_t>(levels == 1 ? v.exemplar_count() : v.levels().back().count));
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::int32_t>(i);
  for (std::size_t k = levels - 1; k >= 1; --k) {
    const HierarchyLevelView& l = v.levels()[k - 1];
    std::vector<std::int32_t> below;
    below.reserve(static_cast<std::size_t>(l.below_count));
    for (const std::int32_t j : order)
      below.insert(below.end(), l.members.begin() + l.member_begin[j],
                   l.members.begin() + l.member_begin[j + 1]);
    order = std::move(below);
  }
  // Bottom up: level 0 by position, each level above spanning its members' ranges.
  range.assign(levels, {});
  range[0].resize(order.size());
  for (std::size_t p = 0; p < order.size(); ++p)
    range[0][order[p]] = {static_cast<std::int32_t>(p), static_cast<std::int32_t>(p + 1)};
  for (std::size_t k = 1; k < levels; ++k) {
    const HierarchyLevelView& l = v.levels()[k - 1];
    range[k].assign(static_cast<std::size_t>(l.count), {INT32_MAX, 0});
    for (std::int64_t i = 0; i < l.below_count; ++i) {
      auto& r = range[k][l.below_owner[i]];
      r.first = std::min(r.first, range[k - 1][i].first);
      r.second = std::max(r.second, range[k - 1][i].second);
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

void ServedIndex::PageRelease::operator()(void* pages) const {
  ::munmap(pages, bytes);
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

  // The top tree, then every group's (small: a level's groups hold its level below once).
  const int top = s->level_count() - 1;
  std::vector<std::int32_t> top_leaves(static_cast<std::size_t>(v.tree().leaf_count));
  for (std::size_t i = 0; i < top_leaves.size(); ++i) top_leaves[i] = static_cast<std::int32_t>(i);
  s->trees_.push_back(serve_tree(v.tree(), top, std::move(top_leaves)));
  s->group_base_.assign(static_cast<std::size_t>(top) + 1, 0);
  for (int k = 1; k <= top; ++k) {
    const HierarchyLevelView& l = v.levels()[k - 1];
    s->group_base_[k] = static_cast<std::int64_t>(s->trees_.size()) - 1;
    for (std::int64_t j = 0; j < l.count; ++j) {
      std::vector<std::int32_t> members(l.members.begin() + l.member_begin[j],
                                        l.members.begin() + l.member_begin[j + 1]);
      s->trees_.push_back(serve_tree(l.group_tree(j), k - 1, std::move(members)));
    }
  }
  for (const ServedTree& t : s->trees_) {
    s->max_tree_nodes_ = std::max(s->max_tree_nodes_, t.node_count());
    s->max_tree_leaves_ = std::max(s->max_tree_leaves_, t.leaf_count());
  }
  s->frames_below_ = count_frames_below(v);
  order_level0(v, s->level0_order_, s->level0_range_);

  // Runs in frame order, then grouped by exemplar (stable, so each group stays in frame order).
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(v.clips().size()); ++c) {
    const ClipView& clip = v.clips()[c];
    std::int64_t f = clip.first_frame;
    const std::int64_t last = clip.first_frame + clip.frame_count;
    while (f < last) {
      const std::int32_t e = v.cluster_of(f);
      std::int64_t g = f + 1;
      while (g < last && v.cluster_of(g) == e) ++g;
      s->runs_by_frame_.push_back({f, g, c, e});
      f = g;
    }
  }
  std::vector<std::int64_t> by_exemplar(s->runs_by_frame_.size());
  for (std::size_t r = 0; r < by_exemplar.size(); ++r)
    by_exemplar[r] = static_cast<std::int64_t>(r);
  std::stable_sort(by_exemplar.begin(), by_exemplar.end(), [&](std::int64_t a, std::int64_t b) {
    return s->runs_by_frame_[a].exemplar < s->runs_by_frame_[b].exemplar;
  });
  s->runs_.resize(by_exemplar.size());
  for (std::size_t r = 0; r < by_exemplar.size(); ++r)
    s->runs_[r] = s->runs_by_frame_[static_cast<std::size_t>(by_exemplar[r])];
  s->frame_rank_ = std::move(by_exemplar);  // run r of runs() is run frame_rank_[r] in frame order
  s->run_offsets_.assign(static_cast<std::size_t>(v.exemplar_count()) + 1, 0);
  for (const ClusterRun& r : s->runs_) ++s->run_offsets_[static_cast<std::size_t>(r.exemplar) + 1];
  for (std::size_t e = 1; e < s->run_offsets_.size(); ++e)
    s->run_offsets_[e] += s->run_offsets_[e - 1];

  // Each level's nodes' segments: the owner of each level-0 exemplar from its level0 range.
  std::vector<std::int32_t> owner(static_cast<std::size_t>(v.exemplar_count()), 0);
  for (std::size_t level = 1; level <= v.levels().size(); ++level) {
    const auto& ranges = s->level0_range_[level];
    for (std::size_t node = 0; node < ranges.size(); ++node) {
      for (std::int32_t q = ranges[node].first; q < ranges[node].second; ++q)
        owner[static_cast<std::size_t>(s->level0_order_[q])] = static_cast<std::int32_t>(node);
    }
    s->node_spans_.push_back(detail::make_node_spans(s->runs_by_frame_, owner,
                                                     static_cast<std::int32_t>(ranges.size())));
  }

  s->frame_clip_.resize(static_cast<std::size_t>(v.frame_count()));
  for (std::int32_t c = 0; c < static_cast<std::int32_t>(v.clips().size()); ++c) {
    const ClipView& clip = v.clips()[c];
    std::fill_n(s->frame_clip_.begin() + clip.first_frame, clip.frame_count, c);
  }

  // Where each frame's 8-bit copy lies (the copies follow the lists' runs), so that a filter's
  // spans of frames are scored from the copy too.
  if (const QuantizedCodesView* q = v.quantized_codes()) {
    const CodeListsView& lists = *v.code_lists();
    s->quantized_position_.resize(static_cast<std::size_t>(v.frame_count()));
    for (std::uint32_t l = 0; l < lists.list_count; ++l) {
      std::uint32_t position = q->positions[l];
      for (std::uint32_t r = lists.list_start[l]; r < lists.list_start[l + 1]; ++r)
        for (std::uint32_t i = 0; i < lists.runs[r].count; ++i)
          s->quantized_position_[lists.runs[r].first + i] = position++;
    }
    s->quantized_ = *q;
    const std::size_t bytes = static_cast<std::size_t>(v.frame_count()) * kCodeDimension;
    constexpr std::size_t kHugePage = std::size_t{2} << 20;
    const std::size_t reserved = (bytes + 2 * kHugePage - 1) / kHugePage * kHugePage;
    void* pages =
        ::mmap(nullptr, reserved, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (pages != MAP_FAILED) {
      s->quantized_pages_ = std::unique_ptr<void, PageRelease>(pages, PageRelease{reserved});
      // From the first huge-page boundary: the kernel backs only aligned 2 MiB with one page.
      auto* aligned = reinterpret_cast<std::uint8_t*>(
          (reinterpret_cast<std::uintptr_t>(pages) + kHugePage - 1) / kHugePage * kHugePage);
      ::madvise(aligned, bytes, MADV_HUGEPAGE);  // a hint: small pages where it is refused
      std::memcpy(aligned, q->codes, bytes);
      ::mprotect(pages, reserved, PROT_READ);
      s->quantized_.codes = aligned;
    }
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
