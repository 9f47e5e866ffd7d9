#include "frame_filter.h"

#include <algorithm>

namespace posetree::daemon::detail {
namespace {

constexpr std::uint8_t kInclude = 1, kExclude = 2;

// Marks the tags of `names` with `flag` in ws.tag_marks (counting the included ones the first
// time each is marked), or fails naming the tag that the index does not have.
bool mark_tags(const ClipTagsView* tags, const fb::Vector<fb::Offset<fb::String>>* names,
               std::uint8_t flag, const char* what, const char* field, std::uint32_t& distinct,
               Workspace& ws, Outcome& failure) {
  if (names == nullptr) return true;
  for (std::uint32_t i = 0; i < names->size(); ++i) {
    const fb::String* name = names->Get(i);
    const std::string_view s = name ? name->string_view() : std::string_view();
    const std::int64_t t = tags ? tags->find(s) : -1;
    if (t < 0) {
      failure = fail(ws, pr::StatusCode::InvalidArgument,
                     "%s: filter.%s[%u] = '%.*s' is not a tag of this index (%zu tags)", what,
                     field, i, static_cast<int>(std::min<std::size_t>(s.size(), 80)), s.data(),
                     tags ? tags->names.size() : std::size_t{0});
      return false;
    }
    if (!(ws.tag_marks[t] & flag)) distinct += flag == kInclude;
    ws.tag_marks[t] |= flag;
  }
  return true;
}

void unmark_tags(const ClipTagsView* tags, const fb::Vector<fb::Offset<fb::String>>* names,
                 Workspace& ws) {
  if (tags == nullptr || names == nullptr) return;
  for (const fb::String* name : *names) {
    const std::int64_t t = tags->find(name ? name->string_view() : std::string_view());
    if (t >= 0) ws.tag_marks[t] = 0;
  }
}

// The excluded ranges as library spans into ws.excluded, sorted by start.
bool collect_excluded(const ServedIndex& index, const fb::Vector<const pr::FrameRange*>* ranges,
                      const char* what, Workspace& ws, Outcome& failure) {
  ws.excluded.clear();
  if (ranges == nullptr) return true;
  bool sorted = true;  // callers usually send them in order: then no sort is needed
  for (std::uint32_t i = 0; i < ranges->size(); ++i) {
    const pr::FrameRange& r = *ranges->Get(i);
    if (r.clip() >= static_cast<std::uint32_t>(index.clip_count())) {
      failure = fail(ws, pr::StatusCode::OutOfRange,
                     "%s: filter.excluded_ranges[%u]: clip %u: the index has %d clips", what, i,
                     r.clip(), index.clip_count());
      return false;
    }
    const ClipView& clip = index.view().clips()[r.clip()];
    if (r.start() >= r.end() || r.end() > static_cast<std::uint64_t>(clip.frame_count)) {
      failure =
          fail(ws, pr::StatusCode::OutOfRange,
               "%s: filter.excluded_ranges[%u] = frames %u..%u of clip %u, not a range "
               "within its %lld frames",
               what, i, r.start(), r.end(), r.clip(), static_cast<long long>(clip.frame_count));
      return false;
    }
    const std::int64_t start = clip.first_frame + r.start();
    sorted = sorted && (ws.excluded.empty() || ws.excluded.back().start <= start);
    ws.excluded.push_back(
        FrameSpan{start, clip.first_frame + r.end(), static_cast<std::int32_t>(r.clip())});
  }
  if (!sorted)
    std::sort(ws.excluded.begin(), ws.excluded.end(),
              [](const FrameSpan& a, const FrameSpan& b) { return a.start < b.start; });
  return true;
}

// Whether clip `c` is mirrored or not as `mirroring` asks.
bool mirroring_passes(const IndexView& view, std::int32_t c, pr::Mirroring mirroring) {
  if (mirroring == pr::Mirroring::Both) return true;
  const bool mirrored = view.clip_mirrors() != nullptr && view.clip_mirrors()->mirrored(c);
  return mirrored == (mirroring == pr::Mirroring::Mirrored);
}

// Whether clip `c` carries every included tag (`need` of them) and no excluded one.
bool clip_passes(const ClipTagsView* tags, std::int32_t c, std::uint32_t need,
                 const Workspace& ws) {
  if (tags == nullptr) return need == 0;
  std::uint32_t matched = 0;
  for (std::uint32_t t = 0; t < tags->tag_count(c); ++t) {
    const std::uint8_t mark = ws.tag_marks[tags->tags_of(c)[t]];
    if (mark & kExclude) return false;
    matched += (mark & kInclude) != 0;
  }
  return matched == need;
}

}  // namespace

bool resolve_filter(const ServedIndex& index, const pr::Filter* filter, const char* what,
                    const Limits& limits, Workspace& ws, Outcome& failure) {
  ws.filtered = false;
  ws.allowed.clear();
  ws.allowed_frames = index.frame_count();
  if (filter == nullptr) return true;
  const auto* include = filter->include_tags();
  const auto* exclude = filter->exclude_tags();
  const auto* ranges = filter->excluded_ranges();
  const std::uint32_t sizes[3] = {include ? include->size() : 0u, exclude ? exclude->size() : 0u,
                                  ranges ? ranges->size() : 0u};
  static constexpr const char* kFields[3] = {"include_tags", "exclude_tags", "excluded_ranges"};
  for (int i = 0; i < 3; ++i) {
    if (sizes[i] > limits.max_list) {
      failure = fail(ws, pr::StatusCode::Oversized, "%s: filter.%s has %u entries, more than %u",
                     what, kFields[i], sizes[i], limits.max_list);
      return false;
    }
  }
  const pr::Mirroring mirroring = filter->mirroring();
  if (mirroring != pr::Mirroring::Both && mirroring != pr::Mirroring::Unmirrored &&
      mirroring != pr::Mirroring::Mirrored) {
    failure = fail(ws, pr::StatusCode::InvalidArgument,
                   "%s: filter.mirroring = %d is not one of "
                   "Both, Unmirrored, Mirrored",
                   what, static_cast<int>(mirroring));
    return false;
  }
  if (sizes[0] + sizes[1] + sizes[2] == 0 && mirroring == pr::Mirroring::Both) return true;
  const ClipTagsView* tags = index.view().clip_tags();
  std::uint32_t need = 0;
  const bool marked = mark_tags(tags, include, kInclude, what, kFields[0], need, ws, failure) &&
                      mark_tags(tags, exclude, kExclude, what, kFields[1], need, ws, failure);
  if (!marked || !collect_excluded(index, ranges, what, ws, failure)) {
    unmark_tags(tags, include, ws);
    unmark_tags(tags, exclude, ws);
    return false;
  }
  ws.filtered = true;
  ws.allowed_frames = 0;
  std::size_t e = 0;  // the next excluded range; they are sorted, and clips are in frame order
  for (std::int32_t c = 0; c < index.clip_count(); ++c) {
    const std::int64_t first = index.first_frame(c);
    const std::int64_t end = first + index.view().clips()[c].frame_count;
    const bool passes =
        clip_passes(tags, c, need, ws) && mirroring_passes(index.view(), c, mirroring);
    std::int64_t cursor = first;
    for (; e < ws.excluded.size() && ws.excluded[e].start < end; ++e) {
      if (passes && ws.excluded[e].start > cursor)
        ws.allowed.push_back(FrameSpan{cursor, ws.excluded[e].start, c});
      cursor = std::max(cursor, ws.excluded[e].end);
    }
    if (passes && cursor < end) ws.allowed.push_back(FrameSpan{cursor, end, c});
  }
  for (const FrameSpan& s : ws.allowed) ws.allowed_frames += s.end - s.start;
  unmark_tags(tags, include, ws);
  unmark_tags(tags, exclude, ws);
  return true;
}

void restrict_spans(std::uint32_t min_length, Workspace& ws) {
  ws.clipped.clear();
  std::size_t a = 0;
  for (const FrameSpan& s : ws.spans) {
    while (a < ws.allowed.size() && ws.allowed[a].end <= s.start) ++a;
    for (std::size_t b = a; b < ws.allowed.size() && ws.allowed[b].start < s.end; ++b) {
      const std::int64_t from = std::max(s.start, ws.allowed[b].start);
      const std::int64_t to = std::min(s.end, ws.allowed[b].end);
      if (to - from >= static_cast<std::int64_t>(std::max(min_length, 1u)))
        ws.clipped.push_back(FrameSpan{from, to, s.clip});
    }
  }
  std::swap(ws.spans, ws.clipped);  // both reserved alike, so neither grows later
}

void collect_allowed_spans(const ServedIndex& index, std::uint32_t min_length, Workspace& ws) {
  collect_spans(index, ws.filtered ? 1 : min_length, ws);
  if (ws.filtered) restrict_spans(min_length, ws);
}

bool frame_allowed(const Workspace& ws, std::int64_t frame) {
  if (!ws.filtered) return true;
  const auto after =
      std::upper_bound(ws.allowed.begin(), ws.allowed.end(), frame,
                       [](std::int64_t f, const FrameSpan& s) { return f < s.start; });
  return after != ws.allowed.begin() && frame < (after - 1)->end;
}

void mark_allowed_frames(std::uint8_t flag, Workspace& ws) {
  for (const FrameSpan& s : ws.allowed)
    std::fill(ws.frame_marks.begin() + s.start, ws.frame_marks.begin() + s.end, flag);
}

}  // namespace posetree::daemon::detail
