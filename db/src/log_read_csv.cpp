// Plain CSV as DAQ programs write it (any delimiter, a decimal comma, a header block, a BOM,
// CRLF), read through a profile in one pass: only the mapped columns are parsed, each value is
// converted to SI and checked where it stands, so a refusal names its line and column.
#include <charconv>
#include <cmath>
#include <cstdio>

#include "pneuforce/core/error.hpp"
#include "profiled_table.hpp"

namespace pneuforce::db::detail {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

// Fields of a line: start offsets, so that messages can give the 1-based column.
void split(std::string_view line, char delimiter, std::vector<std::string_view>& fields, std::vector<int>& starts) {
  fields.clear();
  starts.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t at = line.find(delimiter, start);
    const std::size_t end = at == std::string_view::npos ? line.size() : at;
    fields.push_back(line.substr(start, end - start));
    starts.push_back(static_cast<int>(start) + 1);
    if (at == std::string_view::npos) return;
    start = at + 1;
  }
}

bool parse_number(std::string_view text, char decimal, double& value) {
  text = unquote(text);
  if (text.empty() || text.size() > 64) return false;
  const char* begin = text.data();
  char buf[65];
  if (decimal != '.') {
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '.') return false;  // a decimal point where the profile says comma
      buf[i] = text[i] == decimal ? '.' : text[i];
    }
    begin = buf;
  }
  if (*begin == '+') ++begin;  // from_chars takes no leading '+', which some tools print
  const char* end = (decimal != '.' ? buf : text.data()) + text.size();
  auto [ptr, ec] = std::from_chars(begin, end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

struct Line {
  std::string_view text;
  int number = 0;
  bool newline = true;
};

class LineCursor {
 public:
  explicit LineCursor(std::string_view text) : text_(text) {}
  bool next(Line& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    line.newline = end != std::string_view::npos;
    if (!line.newline) end = text_.size();
    line.text = text_.substr(pos_, end - pos_);
    if (!line.text.empty() && line.text.back() == '\r') line.text.remove_suffix(1);
    line.number = ++number_;
    pos_ = end + 1;
    return true;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  int number_ = 0;
};

class CsvReader {
 public:
  CsvReader(std::string_view text, const std::string& source, const LogProfile& profile)
      : text_(text), profile_(profile) {
    table_.source = source;
  }

  ProfiledTable read() {
    had_bom_ = strip_bom(text_);
    LineCursor cursor(text_);
    Line line;
    int skipped = 0;
    bool have_first = false;
    while (cursor.next(line)) {
      if (skipped < profile_.skip_lines) {
        ++skipped;
        continue;
      }
      if (is_comment(line.text)) continue;
      if (trim(line.text).empty()) {
        // Trailing empty lines are common; one inside the data is a damaged file.
        if (have_first && blank_at_ == 0) blank_at_ = line.number;
        continue;
      }
      if (!have_first) {
        have_first = true;
        first_line(line);
        if (profile_.header) continue;
      }
      if (blank_at_) fail(blank_at_, 1, "expected a data row, found an empty line within the data");
      row(line);
    }
    if (!have_first)
      fail(0, 0,
           std::string("expected ") + (profile_.header ? "a header row" : "data rows") + ", found " +
               (skipped < profile_.skip_lines ? "fewer lines than [file] skip_lines"
                                              : "no line that is not empty or a comment"));
    if (table_.rows() == 0) fail(0, 0, "expected at least one data row after the header");
    return std::move(table_);
  }

 private:
  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    throw InputError(located(table_.source, line, column, message));
  }

  bool is_comment(std::string_view text) const {
    return !profile_.comment.empty() && trim(text).substr(0, profile_.comment.size()) == profile_.comment;
  }

  // The header (or, without one, the first data row): fixes the field count and where each
  // mapped channel is.
  void first_line(const Line& line) {
    split(line.text, profile_.delimiter, fields_, starts_);
    width_ = fields_.size();
    header_line_ = line.number;
    wanted_.assign(width_, 0);
    picked_.assign(width_, {});
    picked_start_.assign(width_, 0);
    for (std::size_t c = 0; c < kChannelCount; ++c) {
      const ChannelMap& map = profile_.channels[c];
      if (!map.mapped) continue;
      std::size_t field = 0;
      if (!map.column.empty()) {
        if (!profile_.header)
          fail(line.number, 1,
               std::string("channel '") + to_string(static_cast<Channel>(c)) + "' is mapped to column '" + map.column +
                   "' by name, but the profile says header = false");
        field = find_column(line, map.column, static_cast<Channel>(c));
      } else {
        if (static_cast<std::size_t>(map.index) > width_)
          fail(line.number, 1,
               std::string("channel '") + to_string(static_cast<Channel>(c)) + "' is mapped to column " +
                   std::to_string(map.index) + " but the " + (profile_.header ? "header" : "first row") + " has " +
                   std::to_string(width_) + " columns" + bom_note(line));
        field = static_cast<std::size_t>(map.index) - 1;
      }
      field_of_[c] = field;
      wanted_[field] = 1;
      mapped_.push_back(c);
      reserve_column(table_.si[c], expected_rows(line));
      table_.label[c] = profile_.header ? "column '" + std::string(unquote(fields_[field])) + "'"
                                        : "column " + std::to_string(field + 1);
    }
  }

  // Rows to reserve for: the file's size over this line's (a row is about as long as the
  // header), so that a one-hour log does not grow its columns by copying.
  std::size_t expected_rows(const Line& line) const { return text_.size() / (line.text.size() + 2) + 16; }

  std::string bom_note(const Line& line) const {
    return had_bom_ && line.number == 1 ? " (after the U+FEFF byte-order mark, which is accepted)" : "";
  }

  std::size_t find_column(const Line& line, const std::string& name, Channel c) const {
    std::size_t found = width_;
    for (std::size_t i = 0; i < width_; ++i) {
      if (unquote(fields_[i]) != name) continue;
      if (found != width_)
        fail(line.number, starts_[i],
             "column '" + name + "' (channel '" + to_string(c) + "') appears twice in the header; expected it once");
      found = i;
    }
    if (found == width_) {
      std::string names;
      for (std::size_t i = 0; i < width_ && names.size() < 200; ++i)
        names += (i ? ", '" : "'") + std::string(unquote(fields_[i])) + "'";
      fail(line.number, 1,
           "column '" + name + "' (the profile's channels." + to_string(c) +
               ".column) is missing; the header on line " + std::to_string(line.number) + " has " +
               visible(names, 240) + bom_note(line));
    }
    return found;
  }

  // One pass over the line that only remembers the mapped fields (a one-hour log is 3.6 M
  // lines); a line with the wrong field count is split again, the slow way, for the message.
  void row(const Line& line) {
    const char* const begin = line.text.data();
    const char* const end = begin + line.text.size();
    const char delimiter = profile_.delimiter;
    std::size_t count = 0;
    const char* field = begin;
    for (const char* p = begin;; ++p) {
      if (p != end && *p != delimiter) continue;
      if (count < width_ && wanted_[count]) {
        picked_[count] = std::string_view(field, static_cast<std::size_t>(p - field));
        picked_start_[count] = static_cast<int>(field - begin) + 1;
      }
      ++count;
      if (p == end) break;
      field = p + 1;
    }
    if (count != width_) {
      split(line.text, delimiter, fields_, starts_);
      const int column = fields_.size() > width_ ? starts_[width_] : static_cast<int>(line.text.size()) + 1;
      fail(line.number, column,
           "expected " + std::to_string(width_) + " fields as on line " + std::to_string(header_line_) + ", found " +
               std::to_string(fields_.size()) + (line.newline ? "" : " (a truncated last line?)"));
    }
    const double period = profile_.sample_period_s.value_or(0.0);
    for (const std::size_t c : mapped_) {
      const std::size_t f = field_of_[c];
      double raw = 0.0;
      if (!parse_number(picked_[f], profile_.decimal, raw))
        fail(line.number, picked_start_[f],
             table_.label[c] + " (channel '" + to_string(static_cast<Channel>(c)) + "'): expected a finite number" +
                 (profile_.decimal == ',' ? " with a decimal comma" : "") + ", found '" + visible(picked_[f]) + "'");
      const ChannelMap& map = profile_.channels[c];
      const double si = to_si(map, raw, profile_.ambient_pa, period);
      if (!value_ok(static_cast<Channel>(c), si))
        fail(line.number, picked_start_[f],
             table_.label[c] + " (channel '" + to_string(static_cast<Channel>(c)) + "'): " +
                 value_problem(static_cast<Channel>(c), si) + " (the file has " + describe_raw(map, raw) + ")");
      table_.si[c].push_back(si);
    }
    if (table_.row_line.empty()) table_.row_line.reserve(expected_rows(line));
    table_.row_line.push_back(line.number);
  }

  std::string_view text_;
  const LogProfile& profile_;
  ProfiledTable table_;
  bool had_bom_ = false;
  std::size_t width_ = 0;
  int header_line_ = 0;
  int blank_at_ = 0;
  std::array<std::size_t, kChannelCount> field_of_{};
  std::vector<std::size_t> mapped_;
  std::vector<std::string_view> fields_;
  std::vector<int> starts_;
  // Per field of a row: whether a channel reads it, and where it was on the last line.
  std::vector<char> wanted_;
  std::vector<std::string_view> picked_;
  std::vector<int> picked_start_;
};

}  // namespace

ProfiledTable read_csv_table(std::string_view text, const std::string& source, const LogProfile& profile) {
  return CsvReader(text, source, profile).read();
}

}  // namespace pneuforce::db::detail
