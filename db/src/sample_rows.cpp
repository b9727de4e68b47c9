#include "sample_rows.hpp"

#include <algorithm>

#include "pneuforce/core/error.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {

const std::vector<std::string>& standard_channels() {
  static const std::vector<std::string> names = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "ps"};
  return names;
}

bool is_standard_channel(const std::string& name) {
  const auto& names = standard_channels();
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::vector<std::string> register_channels(sql::Connection& db, std::int64_t run_no, const std::string& id,
                                           const std::vector<std::string>& columns) {
  if (columns.empty()) throw InputError("run " + id + ": samples need at least one column");
  if (db.scalar_integer("SELECT count(*) FROM channels WHERE run_no = " + std::to_string(run_no)) != 0)
    throw InputError("run " + id + ": already has samples; a run holds one set of samples");
  auto& s = db.prepare("INSERT INTO channels (run_no, position, name) VALUES (?, ?, ?)");
  std::vector<std::string> standard;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].empty()) throw InputError("run " + id + ": column " + std::to_string(c + 1) + " has no name");
    if (std::find(columns.begin(), columns.begin() + static_cast<std::ptrdiff_t>(c), columns[c]) != columns.begin() + static_cast<std::ptrdiff_t>(c))
      throw InputError("run " + id + ": column '" + columns[c] + "' appears twice");
    s.bind(1, run_no).bind(2, static_cast<std::int64_t>(c)).bind(3, columns[c]).run();
    standard.push_back(is_standard_channel(columns[c]) ? columns[c] : std::string());
  }
  return standard;
}

SampleRowInserter::SampleRowInserter(sql::Connection& db, std::int64_t run_no, const std::vector<std::string>& columns)
    : run_no_(run_no) {
  std::string names = "run_no, k", marks = "?, ?";
  for (const auto& channel : standard_channels()) {
    const auto it = std::find(columns.begin(), columns.end(), channel);
    if (it == columns.end()) continue;
    standard_.push_back(static_cast<std::size_t>(it - columns.begin()));
    names += ", " + channel;
    marks += ", ?";
  }
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (!is_standard_channel(columns[c])) extras_.push_back(c);
  sample_ = &db.prepare("INSERT INTO samples (" + names + ") VALUES (" + marks + ")");
  if (!extras_.empty()) extra_ = &db.prepare("INSERT INTO sample_extras (run_no, channel, k, value) VALUES (?, ?, ?, ?)");
}

void SampleRowInserter::insert(std::int64_t k, const double* values) {
  sample_->bind(1, run_no_).bind(2, k);
  int i = 3;
  for (std::size_t c : standard_) sample_->bind(i++, values[c]);
  sample_->run();
  for (std::size_t c : extras_)
    extra_->bind(1, run_no_).bind(2, static_cast<std::int64_t>(c)).bind(3, k).bind(4, values[c]).run();
}

}  // namespace pneuforce::db
