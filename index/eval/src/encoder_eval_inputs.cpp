// The encoder evaluation's inputs: CSV files, the shared data's takes of each rig, their import,
// and the action annotations and description categories that label windows.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

#include "posetree/core/text_input.h"
#include "posetree/eval/encoder_eval.h"
#include "posetree/import/motion_importer.h"

namespace posetree::encoder_eval {
namespace fs = std::filesystem;

Result<std::vector<CsvRecord>> parse_csv(std::string_view text, const std::string& path) {
  std::vector<CsvRecord> records;
  CsvRecord record;
  std::string field;
  int line = 1;
  record.line = 1;
  bool quoted = false;
  bool any = false;  // the current record has content
  int quote_line = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field.push_back('"');
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field.push_back(c);
      }
      continue;
    }
    if (c == '"') {
      quoted = true;
      quote_line = line;
      any = true;
    } else if (c == ',') {
      record.fields.push_back(std::move(field));
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) {
        record.fields.push_back(std::move(field));
        records.push_back(std::move(record));
      }
      field.clear();
      record = CsvRecord{};
      any = false;
      ++line;
      record.line = line;
    } else {
      field.push_back(c);
      any = true;
    }
  }
  if (quoted) return Error{where(path, quote_line) + "quoted field is not closed"};
  if (any || !field.empty()) {
    record.fields.push_back(std::move(field));
    records.push_back(std::move(record));
  }
  return records;
}

namespace {

std::string trim(std::string_view s) {
  std::size_t a = 0;
  std::size_t b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::string(s.substr(a, b - a));
}

Result<std::vector<CsvRecord>> read_csv(const std::string& path) {
  Result<std::string> text = read_text_file(path, std::size_t{64} << 20);
  if (!text) return text.error();
  return parse_csv(text.value(), path);
}

// The files with extension `ext` anywhere below `dir` (CMU's subject folders or a flat folder).
std::vector<fs::path> files_with(const fs::path& dir, const std::string& ext) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (fs::recursive_directory_iterator
           it(dir, fs::directory_options::follow_directory_symlink, ec),
       last;
       !ec && it != last; it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ext) out.push_back(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

Result<std::vector<Take>> distinct_takes(const std::string& cmu_dir) {
  const fs::path root(cmu_dir);
  std::vector<Take> takes;
  std::set<std::string> names;
  for (const fs::path& p : files_with(root / "asf-amc", ".amc")) {
    if (names.insert(p.stem().string()).second) takes.push_back({p.stem().string(), p.string(), 0});
  }
  if (takes.empty()) return Error{cmu_dir + ": no ASF/AMC trials in asf-amc/*/ (is it CMU data?)"};
  std::vector<fs::path> bvh = files_with(root / "bvh-daz", ".bvh");
  for (const fs::path& p : files_with(root / "bvh-mb", ".bvh")) bvh.push_back(p);
  for (const fs::path& p : bvh) {
    if (names.insert(p.stem().string()).second) takes.push_back({p.stem().string(), p.string(), 1});
  }
  std::sort(takes.begin(), takes.end(),
            [](const Take& a, const Take& b) { return a.name < b.name; });
  return takes;
}

std::string take_rig(const Take& take) {
  const std::string path = fs::path(take.path).generic_string();
  if (fs::path(path).extension() == ".amc") return "asf";
  if (path.find("/bvh-daz/") != std::string::npos) return "daz";
  if (path.find("/bvh-mb/") != std::string::npos) return "mb";
  return "other";
}

std::vector<Take> takes_of_rig(const std::vector<Take>& takes, std::string_view rig) {
  std::vector<Take> out;
  for (const Take& t : takes) {
    if (rig == "all" || take_rig(t) == rig) out.push_back(t);
  }
  return out;
}

std::vector<Take> takes_without_prefixes(const std::vector<Take>& takes,
                                         const std::vector<std::string>& prefixes) {
  std::vector<Take> out;
  for (const Take& t : takes) {
    const bool excluded = std::any_of(prefixes.begin(), prefixes.end(), [&](const std::string& p) {
      return t.name.compare(0, p.size(), p) == 0;
    });
    if (!excluded) out.push_back(t);
  }
  return out;
}

std::vector<Take> takes_in_rig(const std::vector<Take>& takes, const std::string& cmu_dir,
                               std::string_view rig) {
  std::vector<Take> out;
  for (const Take& t : takes) {
    const std::string subject = t.name.substr(0, t.name.find('_'));
    const fs::path root(cmu_dir);
    std::vector<fs::path> candidates;
    if (rig == "asf") candidates = {root / "asf-amc" / subject / (t.name + ".amc")};
    // The BVH folders hold subjects' folders (bvh-daz) or the files themselves (bvh-mb).
    if (rig == "daz" || rig == "mb") {
      const fs::path dir = root / (rig == "daz" ? "bvh-daz" : "bvh-mb");
      candidates = {dir / subject / (t.name + ".bvh"), dir / (t.name + ".bvh")};
    }
    std::error_code ec;
    for (const fs::path& p : candidates) {
      if (!fs::is_regular_file(p, ec)) continue;
      out.push_back({t.name, p.string(), rig == "asf" ? std::size_t{0} : std::size_t{1}});
      break;
    }
  }
  return out;
}

TakeSplit split_takes(const std::vector<Take>& takes, int every) {
  TakeSplit split;
  for (std::size_t k = 0; k < takes.size(); ++k) {
    const bool held = every > 0 && static_cast<int>(k % every) == every - 1;
    (held ? split.held_out : split.train).push_back(takes[k]);
  }
  return split;
}

Result<PoseSet> import_takes(const std::vector<Take>& takes, double fps,
                             std::string_view normalization) {
  Result<Normalization> mode = parse_normalization(normalization);
  if (!mode) return mode.error();
  PoseSet set;
  for (const Take& t : takes) {
    ImportOptions options;
    options.target_fps = fps;
    options.normalization = mode.value();
    options.skip_frames = t.skip_frames;
    Result<ImportedClip> clip = import_clip(t.path, options);
    if (!clip) return clip.error();
    ClipRecord rec;
    rec.name = t.name;
    rec.source = t.path;
    rec.first_frame = set.frame_count();
    rec.frame_count = static_cast<std::int64_t>(clip.value().poses.size() / kPoseFloats);
    rec.fps = fps;
    set.poses.insert(set.poses.end(), clip.value().poses.begin(), clip.value().poses.end());
    set.clips.push_back(rec);
  }
  return set;
}

PoseSet spread_subset(const PoseSet& set, std::int64_t frames) {
  const double share =
      std::min(1.0, static_cast<double>(frames) / std::max<std::int64_t>(1, set.frame_count()));
  PoseSet out;
  std::int64_t seen = 0;
  for (const ClipRecord& c : set.clips) {
    seen += c.frame_count;
    // Kept while the kept frames lag the share of the frames seen so far (by half this clip).
    if (static_cast<double>(out.frame_count()) + 0.5 * c.frame_count > share * seen) continue;
    ClipRecord kept = c;
    kept.first_frame = out.frame_count();
    const auto begin = set.poses.begin() + c.first_frame * kPoseFloats;
    out.poses.insert(out.poses.end(), begin, begin + c.frame_count * kPoseFloats);
    out.clips.push_back(kept);
  }
  return out;
}

ActionRange convert_24fps_range(std::int64_t a, std::int64_t b, double fps) {
  // First frame k with k / fps >= (a - 1) / 24; last with k / fps < b / 24. The small slack
  // keeps exact multiples (k / fps == t) on the right side despite rounding.
  ActionRange r;
  r.first = static_cast<std::int64_t>(std::ceil((a - 1) * fps / 24.0 - 1e-9));
  r.last = static_cast<std::int64_t>(std::ceil(b * fps / 24.0 - 1e-9)) - 1;
  return r;
}

namespace {

// "a - b" (spaces optional) with 1 <= a <= b.
Result<ActionRange> parse_range(std::string_view text, double fps, const std::string& path,
                                int line) {
  const std::string s = trim(text);
  const std::size_t dash = s.find('-');
  if (dash == std::string::npos) {
    return Error{where(path, line) + "range '" + s + "' is not 'first - last'"};
  }
  const std::string a_text = trim(std::string_view(s).substr(0, dash));
  const std::string b_text = trim(std::string_view(s).substr(dash + 1));
  Result<long long> a = parse_count(a_text, 100'000'000, path, line);
  if (!a) return a.error();
  Result<long long> b = parse_count(b_text, 100'000'000, path, line);
  if (!b) return b.error();
  if (a.value() < 1 || b.value() < a.value()) {
    return Error{where(path, line) + "range '" + s + "' is empty or starts before frame 1"};
  }
  return convert_24fps_range(a.value(), b.value(), fps);
}

}  // namespace

Result<std::map<std::string, std::vector<ActionRange>>> read_action_annotations(
    const std::string& path, double fps) {
  Result<std::vector<CsvRecord>> csv = read_csv(path);
  if (!csv) return csv.error();
  const std::vector<CsvRecord>& rows = csv.value();
  if (rows.empty() || rows[0].fields.empty() || trim(rows[0].fields[0]) != "file") {
    return Error{where(path, 1) + "expected a header starting with 'file'"};
  }
  // Action columns are headed "N - name".
  std::vector<std::pair<std::size_t, std::string>> columns;
  for (std::size_t c = 1; c < rows[0].fields.size(); ++c) {
    const std::string h = trim(rows[0].fields[c]);
    const std::size_t dash = h.find(" - ");
    if (dash == std::string::npos || dash == 0 ||
        !std::all_of(h.begin(), h.begin() + dash, [](char ch) { return std::isdigit(ch); })) {
      continue;
    }
    columns.push_back({c, to_lower(trim(h.substr(dash + 3)))});
  }
  if (columns.empty()) return Error{where(path, 1) + "no action columns ('N - name')"};
  std::map<std::string, std::vector<ActionRange>> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const CsvRecord& row = rows[r];
    if (row.fields.size() != rows[0].fields.size()) {
      return Error{where(path, row.line) + std::to_string(row.fields.size()) +
                   " fields, the header " + std::to_string(rows[0].fields.size())};
    }
    const std::string take = trim(row.fields[0]);
    if (take.empty()) return Error{where(path, row.line) + "no take name"};
    std::vector<ActionRange>& ranges = out[take];
    for (const auto& [c, action] : columns) {
      std::string_view cell = row.fields[c];
      if (trim(cell).empty()) continue;
      std::size_t start = 0;
      while (start <= cell.size()) {
        std::size_t end = cell.find(',', start);
        if (end == std::string_view::npos) end = cell.size();
        Result<ActionRange> range =
            parse_range(cell.substr(start, end - start), fps, path, row.line);
        if (!range) return range.error();
        range.value().action = action;
        ranges.push_back(range.value());
        start = end + 1;
      }
    }
  }
  return out;
}

std::string description_category(std::string_view long_label) {
  std::string first = trim(long_label.substr(0, long_label.find(',')));
  const std::size_t dash = first.find(" - ");
  if (dash != std::string::npos) first = trim(std::string_view(first).substr(dash + 3));
  return to_lower(first);
}

Result<std::map<std::string, std::string>> read_description_categories(const std::string& path) {
  Result<std::vector<CsvRecord>> csv = read_csv(path);
  if (!csv) return csv.error();
  const std::vector<CsvRecord>& rows = csv.value();
  if (rows.empty() || rows[0].fields.size() != 3 || trim(rows[0].fields[0]) != "motion_id") {
    return Error{where(path, 1) + "expected the header 'motion_id,short_label,long_label'"};
  }
  std::map<std::string, std::string> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const CsvRecord& row = rows[r];
    if (row.fields.size() != 3) {
      return Error{where(path, row.line) + std::to_string(row.fields.size()) +
                   " fields, expected 3"};
    }
    const std::string category = description_category(row.fields[2]);
    if (trim(row.fields[0]).empty() || category.empty()) {
      return Error{where(path, row.line) + "empty motion id or description"};
    }
    out[trim(row.fields[0])] = category;
  }
  return out;
}

}  // namespace posetree::encoder_eval
