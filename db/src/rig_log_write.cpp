#include <charconv>
#include <fstream>
#include <stdexcept>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::db {

std::optional<std::size_t> RigLog::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  return std::nullopt;
}

const std::vector<double>& RigLog::column(const std::string& name) const {
  auto i = column_index(name);
  if (!i) throw std::out_of_range("rig log has no column '" + name + "'");
  return data[*i];
}

std::vector<double>& RigLog::add_column(const std::string& name) {
  if (auto i = column_index(name)) return data[*i];
  columns.push_back(name);
  data.emplace_back();
  return data.back();
}

std::optional<std::string> RigLog::meta(const std::string& key) const {
  for (const auto& [k, v] : metadata)
    if (k == key) return v;
  return std::nullopt;
}

void RigLog::set_meta(const std::string& key, const std::string& value) {
  for (auto& [k, v] : metadata)
    if (k == key) {
      v = value;
      return;
    }
  metadata.emplace_back(key, value);
}

namespace {
// Shortest text that reads back to the same double, in plain decimals when that stays short
// (300000 rather than 3e+05, which is what an engineer writes for a pressure), else in the
// shortest form at all (1e-300).
void append_number(std::string& out, double value) {
  char buf[400];
  std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::fixed);
  if (r.ec != std::errc() || r.ptr - buf > 20) r = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, r.ptr);
}
}  // namespace

std::string format_number(double value) {
  std::string out;
  append_number(out, value);
  return out;
}

std::string rig_log_to_string(const RigLog& log) {
  std::string out;
  out.reserve(64 + log.rows() * log.columns.size() * 12);
  out += "# ";
  out += kRigLogFormatLine;
  out += '\n';
  for (const auto& [key, value] : log.metadata) out += "# " + key + ": " + value + "\n";
  for (std::size_t c = 0; c < log.columns.size(); ++c) {
    if (c) out += ',';
    out += log.columns[c];
  }
  out += '\n';
  const std::size_t rows = log.rows();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < log.columns.size(); ++c) {
      if (c) out += ',';
      append_number(out, log.data[c][r]);
    }
    out += '\n';
  }
  return out;
}

void write_rig_log(const RigLog& log, const std::string& path) {
  // Write beside the target and rename, so that a crash never leaves half a log under the
  // final name.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path + ": cannot open for writing");
    const std::string text = rig_log_to_string(log);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw InputError(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw InputError(path + ": cannot rename " + tmp + " into place");
}

}  // namespace pneuforce::db
