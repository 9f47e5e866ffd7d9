#include "posetree/format/hierarchy_section.h"

#include <algorithm>

#include "section_bytes.h"

namespace posetree {
namespace {

using section_bytes::append;
using section_bytes::get;

constexpr std::size_t kHeader = 64;

std::size_t padded(std::size_t bytes, std::size_t to) {
  return (bytes + to - 1) / to * to;
}

void pad(std::string& out, std::size_t to) {
  out.resize(padded(out.size(), to), '\0');
}

std::string level_name(std::size_t k) {
  return "level " + std::to_string(k);
}

}  // namespace

std::int64_t group_edge_count(std::int64_t members) {
  return members <= 1 ? 0 : members == 2 ? 1 : 2 * members - 3;
}

std::string encode_hierarchy(const std::vector<IndexLevel>& levels) {
  std::string out;
  std::uint64_t edges = 0;
  for (const IndexLevel& l : levels)
    for (const UnrootedTree& t : l.group_trees) edges += t.edges.size();
  append<std::uint32_t>(out, static_cast<std::uint32_t>(levels.size()));
  append<std::uint32_t>(out, 0);
  append<std::uint64_t>(out, edges);
  pad(out, kHeader);
  for (const IndexLevel& l : levels) {
    append<std::uint64_t>(out, l.exemplars.size());
    append<std::uint64_t>(out, l.below_owner.size());
  }
  pad(out, 64);
  for (const IndexLevel& l : levels) {
    for (std::int64_t f : l.exemplars) append<std::int64_t>(out, f);
    for (std::int32_t o : l.below_owner) append<std::int32_t>(out, o);
    pad(out, 8);
    for (const UnrootedTree& t : l.group_trees) {
      for (const auto& [u, v] : t.edges) {
        append<std::uint32_t>(out, static_cast<std::uint32_t>(u));
        append<std::uint32_t>(out, static_cast<std::uint32_t>(v));
      }
    }
  }
  return out;
}

UnrootedTree HierarchyLevelView::group_tree(std::int64_t group) const {
  UnrootedTree t;
  const auto m = static_cast<int>(member_count(group));
  t.leaf_count = m;
  t.node_count = m <= 2 ? m : 2 * m - 2;
  const std::int64_t first = edge_begin[group], last = edge_begin[group + 1];
  t.edges.reserve(static_cast<std::size_t>(last - first));
  for (std::int64_t e = first; e < last; ++e)
    t.edges.push_back({static_cast<int>(edges[2 * e]), static_cast<int>(edges[2 * e + 1])});
  return t;
}

Result<std::vector<HierarchyLevelView>> view_hierarchy(std::string_view bytes,
                                                       const std::int64_t* level0,
                                                       std::int64_t level0_count) {
  if (bytes.size() < kHeader) return Error{"shorter than its header"};
  const auto levels = get<std::uint32_t>(bytes.data());
  const auto total_edges = get<std::uint64_t>(bytes.data() + 8);
  if (levels == 0 || levels > 64) return Error{"level count " + std::to_string(levels)};
  const std::size_t table_end = kHeader + padded(16 * std::size_t{levels}, 64);
  if (bytes.size() < table_end) return Error{"shorter than its level table"};
  std::vector<HierarchyLevelView> out(levels);
  std::size_t at = table_end;
  std::uint64_t edges_seen = 0;
  const std::int64_t* below_frames = level0;
  std::int64_t below = level0_count;
  for (std::size_t k = 0; k < levels; ++k) {
    HierarchyLevelView& v = out[k];
    const char* row = bytes.data() + kHeader + 16 * k;
    const auto count = get<std::uint64_t>(row);
    const auto below_count = get<std::uint64_t>(row + 8);
    // Each level is smaller than the one below (AP keeps fewer exemplars than members).
    if (below_count != static_cast<std::uint64_t>(below) || count == 0 || count >= below_count)
      return Error{level_name(k + 1) + ": " + std::to_string(count) + " exemplars over " +
                   std::to_string(below_count) + ", the level below has " + std::to_string(below)};
    v.count = static_cast<std::int64_t>(count);
    v.below_count = below;
    const std::size_t frames_bytes = 8 * count, owners_bytes = padded(4 * below_count, 8);
    if (bytes.size() - at < frames_bytes + owners_bytes)
      return Error{level_name(k + 1) + ": past the end of the section"};
    v.exemplars = reinterpret_cast<const std::int64_t*>(bytes.data() + at);
    v.below_owner = reinterpret_cast<const std::int32_t*>(bytes.data() + at + frames_bytes);
    at += frames_bytes + owners_bytes;

    // Owners in range; members grouped by owner (a counting sort keeps them ascending).
    v.member_begin.assign(count + 1, 0);
    for (std::int64_t i = 0; i < below; ++i) {
      const std::int32_t o = v.below_owner[i];
      if (o < 0 || static_cast<std::uint64_t>(o) >= count)
        return Error{level_name(k + 1) + ": owner of exemplar " + std::to_string(i) +
                     " below is out of range"};
      ++v.member_begin[static_cast<std::size_t>(o) + 1];
    }
    for (std::size_t j = 1; j <= count; ++j) v.member_begin[j] += v.member_begin[j - 1];
    v.members.resize(static_cast<std::size_t>(below));
    std::vector<std::int64_t> next(v.member_begin.begin(), v.member_begin.end() - 1);
    for (std::int64_t i = 0; i < below; ++i)
      v.members[static_cast<std::size_t>(next[v.below_owner[i]]++)] = static_cast<std::int32_t>(i);

    // Exemplars sorted, each a member of its own group (the same frame one level down).
    v.edge_begin.assign(count + 1, 0);
    for (std::int64_t j = 0; j < v.count; ++j) {
      const std::int64_t f = v.exemplars[j];
      if (j > 0 && f <= v.exemplars[j - 1])
        return Error{level_name(k + 1) + ": exemplar " + std::to_string(j) + " is not sorted"};
      const std::int64_t m = v.member_count(j);
      if (m == 0 || m > 65536)
        return Error{level_name(k + 1) + ": exemplar " + std::to_string(j) + " owns " +
                     std::to_string(m) + " members (1 to 65536: CenterView's counts are 16-bit)"};
      const std::int32_t* first = &v.members[static_cast<std::size_t>(v.member_begin[j])];
      const bool owns_itself = std::any_of(first, first + m, [&](std::int32_t i) {
        return below_frames[i] == f && v.below_owner[i] == j;
      });
      if (!owns_itself)
        return Error{level_name(k + 1) + ": exemplar " + std::to_string(j) + " (frame " +
                     std::to_string(f) + ") is not among its own members"};
      v.edge_begin[j + 1] = v.edge_begin[j] + group_edge_count(m);
    }
    const auto level_edges = static_cast<std::uint64_t>(v.edge_begin[count]);
    if (bytes.size() - at < 8 * level_edges)
      return Error{level_name(k + 1) + ": group trees past the end of the section"};
    v.edges = reinterpret_cast<const std::uint32_t*>(bytes.data() + at);
    at += 8 * level_edges;
    edges_seen += level_edges;
    for (std::int64_t j = 0; j < v.count; ++j) {
      if (v.member_count(j) < 2) continue;
      if (Status s = validate_tree(v.group_tree(j)); !s)
        return Error{level_name(k + 1) + ": group " + std::to_string(j) + ": " + s.error().message};
    }
    below_frames = v.exemplars;
    below = v.count;
  }
  if (edges_seen != total_edges || at != bytes.size())
    return Error{"size disagrees with its counts"};
  return out;
}

}  // namespace posetree
