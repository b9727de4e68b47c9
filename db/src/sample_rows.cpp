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
    if (std::find(columns.begin(), columns.begin() + static_cast<std::ptrdiff_t>(c), columns[c]) !=
        columns.begin() + static_cast<std::ptrdiff_t>(c))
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
  const std::string row = "(" + marks + ")";
  std::string block = row;
  for (int r = 1; r < kBlockRows; ++r) block += ", " + row;
  sample_ = &db.prepare("INSERT INTO samples (" + names + ") VALUES " + row);
  sample_block_ = &db.prepare("INSERT INTO samples (" + names + ") VALUES " + block);
  // SQLite allows 32766 parameters per statement; a log with hundreds of extras inserts them
  // one value at a time instead.
  if (extras_.empty() || std::size_t{4} * kBlockRows * extras_.size() > 32000) {
    if (!extras_.empty())
      extra_ = &db.prepare("INSERT INTO sample_extras (run_no, channel, k, value) VALUES (?, ?, ?, ?)");
    return;
  }
  std::string extra_block = "(?, ?, ?, ?)";
  for (std::size_t r = 1; r < kBlockRows * extras_.size(); ++r) extra_block += ", (?, ?, ?, ?)";
  extra_ = &db.prepare("INSERT INTO sample_extras (run_no, channel, k, value) VALUES (?, ?, ?, ?)");
  extra_block_ = &db.prepare("INSERT INTO sample_extras (run_no, channel, k, value) VALUES " + extra_block);
}

void SampleRowInserter::bind_sample(sql::Statement& s, int& i, std::int64_t k, const double* values) {
  s.bind(i++, run_no_);
  s.bind(i++, k);
  for (std::size_t c : standard_) s.bind(i++, values[c]);
}

void SampleRowInserter::insert(std::int64_t k, const double* values) {
  int i = 1;
  bind_sample(*sample_, i, k, values);
  sample_->run();
  for (std::size_t c : extras_)
    extra_->bind(1, run_no_).bind(2, static_cast<std::int64_t>(c)).bind(3, k).bind(4, values[c]).run();
}

void SampleRowInserter::insert_block(std::int64_t k0, const double* const* rows) {
  int i = 1;
  for (int r = 0; r < kBlockRows; ++r) bind_sample(*sample_block_, i, k0 + r, rows[r]);
  sample_block_->run();
  if (extras_.empty()) return;
  if (!extra_block_) {
    for (int r = 0; r < kBlockRows; ++r)
      for (std::size_t c : extras_)
        extra_->bind(1, run_no_).bind(2, static_cast<std::int64_t>(c)).bind(3, k0 + r).bind(4, rows[r][c]).run();
    return;
  }
  // Extras by channel, then k: the order of the table's key, so each block appends.
  i = 1;
  for (std::size_t c : extras_)
    for (int r = 0; r < kBlockRows; ++r) {
      extra_block_->bind(i++, run_no_);
      extra_block_->bind(i++, static_cast<std::int64_t>(c));
      extra_block_->bind(i++, k0 + r);
      extra_block_->bind(i++, rows[r][c]);
    }
  extra_block_->run();
}

}  // namespace pneuforce::db
