#include "posetree/core/text_input.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>

namespace posetree {

Result<std::string> read_text_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return Error{path + ": cannot open file: " + std::strerror(errno)};
  const std::streamoff size = in.tellg();
  if (size < 0) return Error{path + ": cannot read file size"};
  if (static_cast<std::size_t>(size) > max_bytes) {
    return Error{path + ": file is " + std::to_string(size) + " bytes, more than the limit of " +
                 std::to_string(max_bytes)};
  }
  std::string text(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (size > 0 && !in.read(text.data(), size)) return Error{path + ": read failed"};
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    const long line = 1 + static_cast<long>(std::count(text.begin(), text.begin() + nul, '\n'));
    return Error{where(path, static_cast<int>(line)) + "binary data (NUL byte): not a text file"};
  }
  return text;
}

bool LineReader::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = text_.find('\n', pos_);
  if (end == std::string_view::npos) end = text_.size();
  line = text_.substr(pos_, end - pos_);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos_ = end + 1;
  ++number_;
  return true;
}

bool LineReader::only_whitespace_left() const {
  for (std::size_t i = pos_; i < text_.size(); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text_[i]))) return false;
  }
  return true;
}

void split_tokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  const auto is_sep = [](char c) {
    return c == ' ' || c == '\t' || c == ',' || c == '\r' || c == '\v' || c == '\f';
  };
  while (i < line.size()) {
    while (i < line.size() && is_sep(line[i])) ++i;
    std::size_t start = i;
    while (i < line.size() && !is_sep(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
}

std::string_view strip_comment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

std::string where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

static std::string shown(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;
  std::string s(token.substr(0, kMaxShown));
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  }
  return token.size() > kMaxShown ? s + "..." : s;
}

Result<double> parse_finite(std::string_view token, const std::string& path, int line) {
  std::string_view digits = token;
  if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::result_out_of_range) {
    return Error{where(path, line) + "number out of range: '" + shown(token) + "'"};
  }
  if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
    return Error{where(path, line) + "not a number: '" + shown(token) + "'"};
  }
  if (!std::isfinite(value)) {
    return Error{where(path, line) + "NaN or infinite value: '" + shown(token) + "'"};
  }
  return value;
}

Result<long long> parse_count(std::string_view token, long long max_value, const std::string& path,
                              int line) {
  long long value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec == std::errc::result_out_of_range || (ec == std::errc() && value > max_value)) {
    return Error{where(path, line) + "count '" + shown(token) + "' is absurd (limit " +
                 std::to_string(max_value) + ")"};
  }
  if (ec != std::errc() || end != token.data() + token.size() || token.empty()) {
    return Error{where(path, line) + "not a whole number: '" + shown(token) + "'"};
  }
  if (value < 0) return Error{where(path, line) + "negative count: '" + shown(token) + "'"};
  return value;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(a[i])) !=
        std::tolower(static_cast<unsigned char>(b[i])))
      return false;
  }
  return true;
}

std::string to_lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool split_csv_record(std::string_view line, std::vector<std::string>& fields) {
  fields.clear();
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return !quoted;
}

}  // namespace posetree
