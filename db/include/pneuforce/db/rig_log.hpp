#pragma once
// The rig log of docs/rig-log.md: metadata lines "# key: value", one header row,
// then one row per control period. Columns are kept by name; required ones are t, u1, u2,
// p1, p2, x, f; optional f_ref and ps; anything else is carried along as an extra.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace pneuforce::db {

inline constexpr const char* kRigLogFormatLine = "pneuforce rig log 1";

struct RigLog {
  // In file order, the format line excluded ("rig", "payload_kg", ... and unknown keys).
  std::vector<std::pair<std::string, std::string>> metadata;
  std::vector<std::string> columns;       // in file order
  std::vector<std::vector<double>> data;  // data[column][row]

  std::size_t rows() const { return data.empty() ? 0 : data.front().size(); }
  // Index of a column, or nullopt.
  std::optional<std::size_t> column_index(const std::string& name) const;
  const std::vector<double>& column(const std::string& name) const;  // throws std::out_of_range
  std::vector<double>& add_column(const std::string& name);
  std::optional<std::string> meta(const std::string& key) const;
  void set_meta(const std::string& key, const std::string& value);
};

// Reads a log strictly per docs/rig-log.md: the first fault (missing required column, a field that
// is not a finite number, time going back or jumping, a pressure at or below 0, a command
// outside [-1.05, 1.05], a wrong field count, a truncated last line, a bad format line) is
// refused with an InputError "FILE:LINE:COLUMN: what was expected"; nothing half-read escapes.
RigLog read_rig_log(const std::string& path);
// The same on text in memory; `source_name` names it in messages.
RigLog rig_log_from_string(std::string_view text, const std::string& source_name);

// Writes the log in the spec's format with every value printed so that it reads back to the
// same double (shortest round-trip representation).
void write_rig_log(const RigLog& log, const std::string& path);
// A number as the writer prints it: the shortest text that reads back to the same double, in
// plain decimals when that is at most 20 characters (300000, 0.001), else shortest (1e-300).
std::string format_number(double value);
std::string rig_log_to_string(const RigLog& log);

}  // namespace pneuforce::db
