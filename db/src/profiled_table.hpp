#pragma once
// The inside of reading a log through a profile: the file's mapped channels already in SI
// (each value checked where it was read, so a refusal can name its line and column), then
// timing and resampling into rig logs.
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "column_memory.hpp"
#include "pneuforce/db/log_profile.hpp"

namespace pneuforce::db::detail {

struct ProfiledTable {
  std::string source;                                              // the log's file name
  std::array<std::vector<double>, kChannelCount> si;               // empty when the channel is not mapped
  std::array<std::string, kChannelCount> label;                    // "column 'P1 [bar]'" / "variable 'p1'"
  std::vector<int> row_line;                                       // CSV: the line of each row; MAT: empty
  std::vector<std::pair<std::string, std::string>> file_metadata;  // MAT metadata struct
  std::size_t rows() const { return si[0].empty() ? si[1].size() : si[0].size(); }
  // "line 12" for a CSV row, "element 12" for a MAT row (1-based).
  std::string where(std::size_t row) const;
  int line(std::size_t row) const { return row_line.empty() ? static_cast<int>(row) + 1 : row_line[row]; }
};

// The value in SI of a raw number of the file (time in `sample` units needs the period).
double to_si(const ChannelMap& map, double raw, double ambient_pa, double period_s);
// Whether an SI value can be stored in its channel: every value finite (a finite number of the
// file can overflow in its unit conversion: 1.5e308 bar), pressures above 0, commands in
// [-1.05, 1.05].
inline bool value_ok(Channel channel, double si) {
  switch (channel) {
    case Channel::p1:
    case Channel::p2:
    case Channel::ps:
      return si > 0.0 && si <= std::numeric_limits<double>::max();
    case Channel::u1:
    case Channel::u2:
      return si >= -1.05 && si <= 1.05;
    default:
      return si >= -std::numeric_limits<double>::max() && si <= std::numeric_limits<double>::max();
  }
}
// Why an SI value cannot be stored in its channel, or "" when value_ok.
std::string value_problem(Channel channel, double si);
// "P1 [bar] = -2 bar gauge" for the messages: what the file said and how it was converted.
std::string describe_raw(const ChannelMap& map, double raw);

// UTF-8 text quoted visibly for a message: a byte-order mark spelled "U+FEFF byte-order mark",
// control characters as hex, at most `max_bytes` of it.
std::string visible(std::string_view text, std::size_t max_bytes = 60);
// Removes a leading UTF-8 byte-order mark; true when there was one.
bool strip_bom(std::string_view& text);

ProfiledTable read_csv_table(std::string_view text, const std::string& source, const LogProfile& profile);
ProfiledTable read_mat_table(const std::string& path, const LogProfile& profile);

// Timing checks, segments and resampling (log_timing.cpp).
ProfiledLog segment_and_resample(ProfiledTable table, const LogProfile& profile);

}  // namespace pneuforce::db::detail
