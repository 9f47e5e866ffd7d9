#include "posetree/build/clip_tags_file.h"

#include <algorithm>
#include <map>
#include <set>

#include "posetree/core/text_input.h"

namespace posetree {
namespace {

std::string_view trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t") - first + 1);
}

// Why `tag` cannot be a tag, or empty when it can.
std::string tag_problem(std::string_view tag) {
  if (tag.empty()) return "is empty";
  if (tag.size() > kMaxTagBytes) return "is longer than " + std::to_string(kMaxTagBytes) + " bytes";
  for (const char c : tag)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "holds a control character";
  return {};
}

}  // namespace

Result<ClipTags> parse_clip_tags_csv(std::string_view text, const std::string& path,
                                     const std::vector<ClipRecord>& clips) {
  std::map<std::string, std::size_t, std::less<>> clip_index;
  for (std::size_t c = 0; c < clips.size(); ++c) clip_index.emplace(clips[c].name, c);
  std::vector<std::set<std::string>> named(clips.size());
  std::vector<int> listed_on(clips.size(), 0);
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string> fields;
  while (lines.next(line)) {
    const int n = lines.number();
    if (trimmed(line).empty() || trimmed(line).front() == '#') continue;
    if (!split_csv_record(line, fields)) return Error{where(path, n) + "unclosed quote"};
    const std::string name(trimmed(fields[0]));
    const auto clip = clip_index.find(name);
    if (clip == clip_index.end()) {
      if (n == 1 && iequals(name, "clip")) continue;  // a header
      return Error{where(path, n) + "clip '" + name + "' is not in the index (" +
                   std::to_string(clips.size()) + " clips)"};
    }
    if (listed_on[clip->second] != 0)
      return Error{where(path, n) + "clip '" + name + "' is listed twice (first on line " +
                   std::to_string(listed_on[clip->second]) + ")"};
    listed_on[clip->second] = n;
    for (std::size_t f = 1; f < fields.size(); ++f) {
      const std::string_view tag = trimmed(fields[f]);
      if (const std::string problem = tag_problem(tag); !problem.empty())
        return Error{where(path, n) + "tag " + std::to_string(f) + " of clip '" + name + "' " +
                     problem};
      named[clip->second].emplace(tag);
    }
  }
  std::set<std::string> all;
  for (const auto& s : named) all.insert(s.begin(), s.end());
  ClipTags tags;
  tags.names.assign(all.begin(), all.end());  // sorted bytewise, as the section wants
  for (const auto& s : named) {
    std::vector<std::uint32_t>& of = tags.of_clip.emplace_back();
    for (const std::string& t : s)  // sorted too, so the indices increase
      of.push_back(static_cast<std::uint32_t>(
          std::lower_bound(tags.names.begin(), tags.names.end(), t) - tags.names.begin()));
  }
  return tags;
}

Result<ClipTags> read_clip_tags_csv(const std::string& path, const std::vector<ClipRecord>& clips) {
  Result<std::string> text = read_text_file(path);
  if (!text) return text.error();
  return parse_clip_tags_csv(text.value(), path, clips);
}

}  // namespace posetree
