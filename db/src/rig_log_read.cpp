// Strict reader of the rig log format (../shared/spec/rig-log.md). A log is either read whole
// or refused at its first fault with "FILE:LINE:COLUMN: what was expected"; nothing half-read
// ever leaves this file.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/rig_log.hpp"
#include "profiled_table.hpp"

namespace pneuforce::db {
namespace {

constexpr std::array<const char*, 7> kRequired = {"t", "u1", "u2", "p1", "p2", "x", "f"};
constexpr double kCommandLimit = 1.05;
constexpr double kStepTolerance = 0.01;

// One physical line of the file, without its line ending.
struct Line {
  std::string_view text;
  int number = 0;
  bool has_newline = true;
};

std::vector<Line> split_lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t start = 0;
  int number = 1;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    const bool newline = end != std::string_view::npos;
    if (!newline) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({line, number++, newline});
    start = end + 1;
  }
  return lines;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The first control character (other than tab) of a text, or npos. Metadata values and column
// names carry none: a carriage return inside one reads back differently once the writer has
// ended its line (found by fuzz_rig_log), and none belongs in a name or a value a person reads.
std::size_t first_control_character(std::string_view s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7f) return i;
  }
  return std::string_view::npos;
}

std::string control_character_name(char c) {
  static const char* const kHex = "0123456789ABCDEF";
  const auto u = static_cast<unsigned char>(c);
  return std::string("0x") + kHex[u >> 4] + kHex[u & 0xf];
}

std::string number_text(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

// A field of a comma-separated line with its 1-based starting column.
struct Field {
  std::string_view text;
  int column = 1;
};

void split_fields(std::string_view line, std::vector<Field>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    out.push_back({line.substr(start, end - start), static_cast<int>(start) + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

std::optional<double> parse_number(std::string_view text) {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

class Reader {
 public:
  Reader(std::string_view text, const std::string& source)
      : source_(source), had_bom_(detail::strip_bom(text)), lines_(split_lines(text)) {}

  RigLog read() {
    std::size_t next = read_metadata();
    if (next >= lines_.size()) fail(last_line_number() + 1, 1, "expected the header row (t,u1,u2,p1,p2,x,f,...), found the end of the file");
    read_header(lines_[next]);
    step_s_ = expected_step(next + 1);
    for (std::size_t i = next + 1; i < lines_.size(); ++i) read_row(lines_[i], i + 1 == lines_.size());
    if (log_.rows() == 0) fail(last_line_number() + 1, 1, "expected at least one data row after the header");
    return std::move(log_);
  }

 private:
  [[noreturn]] void fail(int line, int column, const std::string& message) const {
    throw InputError(located(source_, line, column, message));
  }
  int last_line_number() const { return lines_.empty() ? 0 : lines_.back().number; }

  std::size_t read_metadata() {
    if (lines_.empty()) fail(1, 1, std::string("expected '# ") + kRigLogFormatLine + "' as the first line, found an empty file");
    read_format_line(lines_.front());
    std::size_t i = 1;
    for (; i < lines_.size() && !lines_[i].text.empty() && lines_[i].text.front() == '#'; ++i) read_meta_line(lines_[i]);
    return i;
  }

  void read_format_line(const Line& line) {
    const std::string_view prefix = "# pneuforce rig log ";
    const std::string_view text = trim(line.text);
    if (text.substr(0, prefix.size()) != prefix)
      fail(line.number, 1, std::string("expected '# ") + kRigLogFormatLine + "' as the first line (the format and its version), found '" +
                               detail::visible(text, 40) + "'" + (had_bom_ ? " after a U+FEFF byte-order mark (accepted)" : "") +
                               "; a plain CSV without this block is read through a log profile (import --profile, docs/log-profiles.md)");
    const std::string_view version = text.substr(prefix.size());
    if (version != "1")
      fail(line.number, static_cast<int>(prefix.size()) + 1,
           "expected format version 1 (the one this build reads), found '" + std::string(version) + "'");
  }

  void read_meta_line(const Line& line) {
    if (const std::size_t at = first_control_character(line.text); at != std::string_view::npos)
      fail(line.number, static_cast<int>(at) + 1,
           "expected printable text in a metadata line, found the control character " + control_character_name(line.text[at]));
    std::string_view body = line.text.substr(1);
    const std::size_t colon = body.find(':');
    const std::string_view key = trim(body.substr(0, colon == std::string_view::npos ? body.size() : colon));
    if (colon == std::string_view::npos || key.empty())
      fail(line.number, 1, "expected a metadata line '# key: value', found '" + std::string(line.text) + "'");
    const std::string k(key);
    if (log_.meta(k)) fail(line.number, 3, "metadata key '" + k + "' appears twice; expected each key once");
    const std::string_view value = trim(body.substr(colon + 1));
    log_.metadata.emplace_back(k, std::string(value));
    if (k == "sample_period_s") {
      auto period = parse_number(value);
      if (!period || *period <= 0.0)
        fail(line.number, static_cast<int>(colon) + 3, "sample_period_s: expected a positive finite number of seconds, found '" + std::string(value) + "'");
      period_s_ = *period;
    }
  }

  void read_header(const Line& line) {
    header_line_ = line.number;
    if (!line.has_newline) fail(line.number, static_cast<int>(line.text.size()) + 1, "truncated header: expected a newline after the column names");
    std::vector<Field> fields;
    split_fields(line.text, fields);
    for (const auto& field : fields) {
      const std::string name(trim(field.text));
      if (name.empty()) fail(line.number, field.column, "expected a column name, found an empty one");
      if (const std::size_t at = first_control_character(field.text); at != std::string_view::npos)
        fail(line.number, field.column + static_cast<int>(at),
             "expected a printable column name, found the control character " + control_character_name(field.text[at]));
      if (name.front() == '#') fail(line.number, field.column, "expected the header row, found a metadata line after other lines");
      if (log_.column_index(name)) fail(line.number, field.column, "column '" + name + "' appears twice; expected each column once");
      log_.add_column(name);
    }
    for (const char* required : kRequired)
      if (!log_.column_index(required))
        fail(line.number, 1, std::string("missing required column '") + required + "' (expected t,u1,u2,p1,p2,x,f in any order)");
    t_ = *log_.column_index("t");
    for (std::size_t c = 0; c < log_.columns.size(); ++c) {
      const std::string& name = log_.columns[c];
      kind_.push_back(name == "p1" || name == "p2" || name == "ps" ? Check::pressure
                      : name == "u1" || name == "u2"               ? Check::command
                                                                   : Check::finite);
    }
  }

  // The step every row must keep: sample_period_s, or the median step of the t column when
  // that key is absent (rows whose t does not parse are left to read_row to refuse).
  double expected_step(std::size_t first_row) const {
    if (period_s_) return *period_s_;
    std::vector<double> t;
    std::vector<Field> fields;
    for (std::size_t i = first_row; i < lines_.size(); ++i) {
      split_fields(lines_[i].text, fields);
      if (fields.size() != log_.columns.size()) continue;
      if (auto v = parse_number(fields[t_].text)) t.push_back(*v);
    }
    std::vector<double> steps;
    for (std::size_t k = 1; k < t.size(); ++k) steps.push_back(t[k] - t[k - 1]);
    if (steps.empty()) return 0.0;
    std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
    return steps[steps.size() / 2];
  }

  void read_row(const Line& line, bool last) {
    if (line.text.empty())
      fail(line.number, 1, last && !line.has_newline ? "truncated last line" : "expected a data row, found an empty line");
    split_fields(line.text, fields_);
    const std::size_t n = log_.columns.size();
    if (!line.has_newline)
      fail(line.number, static_cast<int>(line.text.size()) + 1,
           "truncated last line: expected " + std::to_string(n) + " fields and a newline (found " + std::to_string(fields_.size()) + " fields and the end of the file)");
    if (fields_.size() != n) {
      const int column = fields_.size() > n ? fields_[n].column : static_cast<int>(line.text.size()) + 1;
      fail(line.number, column, "expected " + std::to_string(n) + " fields as in the header on line " + std::to_string(header_line_) + ", found " + std::to_string(fields_.size()));
    }
    for (std::size_t c = 0; c < n; ++c) log_.data[c].push_back(checked_value(line, c));
    check_time(line);
  }

  double checked_value(const Line& line, std::size_t c) const {
    const Field& field = fields_[c];
    const std::string& name = log_.columns[c];
    auto value = parse_number(field.text);
    if (!value) fail(line.number, field.column, "column '" + name + "': expected a finite number, found '" + std::string(field.text) + "'");
    if (kind_[c] == Check::pressure && *value <= 0.0)
      fail(line.number, field.column, "column '" + name + "': expected an absolute pressure above 0 Pa, found " + std::string(trim(field.text)));
    if (kind_[c] == Check::command && std::abs(*value) > kCommandLimit)
      fail(line.number, field.column, "column '" + name + "': expected a command in [-1.05, 1.05], found " + std::string(trim(field.text)));
    return *value;
  }

  void check_time(const Line& line) const {
    const auto& t = log_.data[t_];
    const std::size_t k = t.size() - 1;
    if (k == 0) return;
    const int column = fields_[t_].column;
    const double step = t[k] - t[k - 1];
    if (step <= 0.0)
      fail(line.number, column, "column 't': expected time to increase, found " + number_text(t[k]) + " s after " + number_text(t[k - 1]) + " s");
    if (std::abs(step - step_s_) > kStepTolerance * step_s_)
      fail(line.number, column, "column 't': expected a uniform step of " + number_text(step_s_) + " s (within 1 %" +
                                    std::string(period_s_ ? " of sample_period_s" : " of the median step") + "), found a step of " + number_text(step) + " s");
  }

  enum class Check { finite, pressure, command };

  const std::string& source_;
  bool had_bom_ = false;  // a UTF-8 byte-order mark (Excel and many Windows tools write one) is skipped
  std::vector<Line> lines_;
  RigLog log_;
  std::optional<double> period_s_;
  double step_s_ = 0.0;
  int header_line_ = 0;
  std::size_t t_ = 0;
  std::vector<Check> kind_;
  std::vector<Field> fields_;
};

}  // namespace

RigLog rig_log_from_string(std::string_view text, const std::string& source_name) {
  return Reader(text, source_name).read();
}

RigLog read_rig_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the rig log for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read failed");
  return rig_log_from_string(buffer.str(), path);
}

}  // namespace pneuforce::db
