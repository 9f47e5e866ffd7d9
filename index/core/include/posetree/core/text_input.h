// Line and token reading shared by the BVH, ASF and AMC readers, with line numbers for errors.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "posetree/core/result.h"

namespace posetree {

// Files larger than this are refused before reading (a motion file is megabytes, not gigabytes).
constexpr std::size_t kMaxTextFileBytes = std::size_t{1} << 30;

// Reads a whole text file; refuses missing, unreadable, oversized and binary (NUL-containing)
// files.
Result<std::string> read_text_file(const std::string& path,
                                   std::size_t max_bytes = kMaxTextFileBytes);

// Walks a text line by line; line numbers start at 1; '\r' before '\n' is dropped.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // The next line without its end, or false at the end of the text.
  bool next(std::string_view& line);
  // The number of the line last returned by next().
  int number() const { return number_; }
  // True when only whitespace is left.
  bool only_whitespace_left() const;

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int number_ = 0;
};

// Splits on whitespace (and commas, which some exporters write between numbers).
void split_tokens(std::string_view line, std::vector<std::string_view>& out);

// Splits one CSV record (RFC 4180 quoting, no embedded newlines) into fields; false on an
// unclosed quote.
bool split_csv_record(std::string_view line, std::vector<std::string>& fields);

// The line up to a '#' comment.
std::string_view strip_comment(std::string_view line);

// "path:line: " prefix for messages.
std::string where(const std::string& path, int line);

// Parses a whole token as a finite double; errors say which token, and whether it was NaN/inf.
Result<double> parse_finite(std::string_view token, const std::string& path, int line);

// Parses a whole token as a non-negative integer no larger than max_value.
Result<long long> parse_count(std::string_view token, long long max_value, const std::string& path,
                              int line);

// Case-insensitive ASCII comparison.
bool iequals(std::string_view a, std::string_view b);

// ASCII lowercase copy.
std::string to_lower(std::string_view s);

}  // namespace posetree
