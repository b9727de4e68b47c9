#include "sample_blocks.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "column_memory.hpp"
#include "pneuforce/core/error.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {
namespace {

static_assert(sizeof(double) == 8 && std::numeric_limits<double>::is_iec559, "blocks hold IEEE 754 doubles");
constexpr bool kLittleEndian = std::endian::native == std::endian::little;

// On a big-endian host the bytes of each double are reversed on the way in and out.
[[maybe_unused]] void reverse_each_double(unsigned char* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) std::reverse(bytes + 8 * i, bytes + 8 * i + 8);
}

}  // namespace

void register_channels(sql::Connection& db, std::int64_t run_no, const std::string& id,
                       const std::vector<std::string>& columns) {
  if (columns.empty()) throw InputError("run " + id + ": samples need at least one column");
  if (db.scalar_integer("SELECT count(*) FROM channels WHERE run_no = " + std::to_string(run_no)) != 0)
    throw InputError("run " + id + ": already has samples; a run holds one set of samples");
  auto& s = db.prepare("INSERT INTO channels (run_no, position, name) VALUES (?, ?, ?)");
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].empty()) throw InputError("run " + id + ": column " + std::to_string(c + 1) + " has no name");
    if (std::find(columns.begin(), columns.begin() + static_cast<std::ptrdiff_t>(c), columns[c]) !=
        columns.begin() + static_cast<std::ptrdiff_t>(c))
      throw InputError("run " + id + ": column '" + columns[c] + "' appears twice");
    s.bind(1, run_no).bind(2, static_cast<std::int64_t>(c)).bind(3, columns[c]).run();
  }
}

BlockInserter::BlockInserter(sql::Connection& db, std::int64_t run_no) : run_no_(run_no) {
  insert_ = &db.prepare("INSERT INTO sample_blocks (run_no, channel, k0, n, data) VALUES (?, ?, ?, ?, ?)");
  erase_ = &db.prepare("DELETE FROM sample_blocks WHERE run_no = ? AND channel = ? AND k0 >= ? AND k0 < ?");
  if constexpr (!kLittleEndian) swapped_.resize(8 * kBlockRows);
}

void BlockInserter::insert(std::int64_t position, std::int64_t k0, const double* values, std::size_t n) {
  if (n == 0 || n > kBlockRows) throw std::logic_error("sample block of " + std::to_string(n) + " rows");
  const void* bytes = values;
  if constexpr (!kLittleEndian) {
    std::memcpy(swapped_.data(), values, 8 * n);
    reverse_each_double(swapped_.data(), n);
    bytes = swapped_.data();
  }
  insert_->bind(1, run_no_)
      .bind(2, position)
      .bind(3, k0)
      .bind(4, static_cast<std::int64_t>(n))
      .bind_blob_static(5, bytes, 8 * n)
      .run();
}

void BlockInserter::erase(std::int64_t position, std::int64_t k0, std::int64_t k1) {
  erase_->bind(1, run_no_).bind(2, position).bind(3, k0).bind(4, k1).run();
}

void insert_sample_columns(BlockInserter& blocks, const std::vector<std::vector<double>>& columns, std::size_t rows) {
  // Channel by channel, k ascending: the order of the table's key, so every block appends.
  for (std::size_t c = 0; c < columns.size(); ++c)
    for (std::size_t k = 0; k < rows; k += kBlockRows)
      blocks.insert(static_cast<std::int64_t>(c), static_cast<std::int64_t>(k), columns[c].data() + k,
                    std::min(kBlockRows, rows - k));
}

std::vector<std::vector<double>> read_sample_columns(sql::Connection& db, std::int64_t run_no, const std::string& id,
                                                     const std::vector<std::string>& channels) {
  std::vector<std::vector<double>> columns(channels.size());
  const auto damaged = [&](std::size_t c, const std::string& what) {
    return std::runtime_error(db.path() + ": run " + id + ", channel '" + channels[c] + "': " + what +
                              "; the samples are damaged");
  };
  auto& sizes = db.prepare("SELECT channel, sum(n) FROM sample_blocks WHERE run_no = ? GROUP BY channel");
  sizes.bind(1, run_no);
  while (sizes.step()) {
    const auto c = sizes.integer(0);
    if (c < 0 || static_cast<std::size_t>(c) >= columns.size())
      throw std::runtime_error(db.path() + ": run " + id + ": blocks of channel " + std::to_string(c) +
                               ", which the run does not have; the samples are damaged");
    reserve_column(columns[static_cast<std::size_t>(c)], static_cast<std::size_t>(sizes.integer(1)));
  }
  sizes.reset();
  auto& blocks = db.prepare("SELECT channel, k0, n, data FROM sample_blocks WHERE run_no = ? ORDER BY channel, k0");
  blocks.bind(1, run_no);
  while (blocks.step()) {
    const auto c = static_cast<std::size_t>(blocks.integer(0));
    std::vector<double>& column = columns[c];
    const auto k0 = blocks.integer(1);
    const auto n = static_cast<std::size_t>(blocks.integer(2));
    const std::string_view bytes = blocks.blob_view(3);
    if (k0 != static_cast<std::int64_t>(column.size()))
      throw damaged(c, "a block starts at row " + std::to_string(k0) + " where row " + std::to_string(column.size()) +
                           " was expected");
    if (bytes.size() != 8 * n)
      throw damaged(c, "the block at row " + std::to_string(k0) + " has " + std::to_string(bytes.size()) +
                           " bytes for " + std::to_string(n) + " values");
    column.resize(column.size() + n);
    double* out = column.data() + column.size() - n;
    std::memcpy(out, bytes.data(), bytes.size());
    if constexpr (!kLittleEndian) reverse_each_double(reinterpret_cast<unsigned char*>(out), n);
  }
  blocks.reset();
  for (std::size_t c = 1; c < columns.size(); ++c)
    if (columns[c].size() != columns[0].size())
      throw damaged(c, "has " + std::to_string(columns[c].size()) + " rows, but channel '" + channels[0] + "' has " +
                           std::to_string(columns[0].size()));
  return columns;
}

std::int64_t stored_rows(sql::Connection& db, std::int64_t run_no) {
  auto& s = db.prepare("SELECT coalesce(sum(n), 0) FROM sample_blocks WHERE run_no = ? AND channel = 0");
  s.bind(1, run_no);
  const std::int64_t rows = s.step() ? s.integer(0) : 0;
  s.reset();
  return rows;
}

BlockMigration move_row_samples_to_blocks(sql::Connection& db) {
  // The standard channels of version 1, in the column order of its samples table.
  static const char* const kStandard[] = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "ps"};
  BlockMigration done;
  std::vector<std::int64_t> runs;
  {
    auto& q = db.prepare("SELECT DISTINCT run_no FROM channels ORDER BY run_no");
    while (q.step()) runs.push_back(q.integer(0));
    q.reset();
  }
  for (const std::int64_t run : runs) {
    // Read as version 1 read them: the standard channels from `samples` in k order, the
    // others from `sample_extras` at their k (NaN where a row has none); NULL is NaN.
    std::vector<std::string> names;
    auto& ch = db.prepare("SELECT name FROM channels WHERE run_no = ? ORDER BY position");
    ch.bind(1, run);
    while (ch.step()) names.push_back(ch.text(0));
    ch.reset();
    std::vector<std::vector<double>> columns(names.size());
    std::string select = "k";
    std::vector<std::size_t> standard;
    for (const char* name : kStandard)
      if (const auto it = std::find(names.begin(), names.end(), name); it != names.end()) {
        select += ", " + std::string(name);
        standard.push_back(static_cast<std::size_t>(it - names.begin()));
      }
    auto& rows = db.prepare("SELECT " + select + " FROM samples WHERE run_no = ? ORDER BY k");
    rows.bind(1, run);
    while (rows.step())
      for (std::size_t i = 0; i < standard.size(); ++i)
        columns[standard[i]].push_back(rows.real(static_cast<int>(i) + 1));
    rows.reset();
    const std::size_t n =
        standard.empty() ? static_cast<std::size_t>(db.scalar_integer(
                               "SELECT count(DISTINCT k) FROM sample_extras WHERE run_no = " + std::to_string(run)))
                         : columns[standard.front()].size();
    auto& extra = db.prepare("SELECT k, value FROM sample_extras WHERE run_no = ? AND channel = ? ORDER BY k");
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (std::find(standard.begin(), standard.end(), c) != standard.end()) continue;
      columns[c].assign(n, std::numeric_limits<double>::quiet_NaN());
      extra.bind(1, run).bind(2, static_cast<std::int64_t>(c));
      while (extra.step()) {
        const auto k = extra.integer(0);
        if (k >= 0 && static_cast<std::size_t>(k) < n) columns[c][static_cast<std::size_t>(k)] = extra.real(1);
      }
      extra.reset();
    }
    BlockInserter blocks(db, run);
    insert_sample_columns(blocks, columns, n);
    ++done.runs;
    done.rows += static_cast<std::int64_t>(n);
  }
  db.exec("DROP VIEW run_samples; DROP VIEW run_extras; DROP TABLE sample_extras; DROP TABLE samples;");
  return done;
}

}  // namespace pneuforce::db
