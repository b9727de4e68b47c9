#pragma once
// Samples as blocks (schema version 2, docs/schema.md): each channel of a run is a sequence of
// rows of `sample_blocks`, each holding up to kBlockRows consecutive values as one BLOB of
// little-endian IEEE 754 doubles. Shared by whole-log imports, the streaming writer, the reader
// and the migration from the row-per-sample tables of version 1.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sqlite.hpp"

namespace pneuforce::db {

// Rows per full block: 8 KB of doubles per channel, a handful of pages.
inline constexpr std::size_t kBlockRows = 1024;

// Writes blocks of one run. Must run inside a transaction to be fast.
class BlockInserter {
 public:
  BlockInserter(sql::Connection& db, std::int64_t run_no);
  // values[0..n) as the rows k0 .. k0+n-1 of the channel at `position` (1 <= n <= kBlockRows).
  // The bytes are bound in place: `values` need only live for the call.
  void insert(std::int64_t position, std::int64_t k0, const double* values, std::size_t n);
  // Removes the channel's blocks that start in [k0, k1).
  void erase(std::int64_t position, std::int64_t k0, std::int64_t k1);

 private:
  std::int64_t run_no_;
  sql::Statement* insert_ = nullptr;
  sql::Statement* erase_ = nullptr;
  std::vector<unsigned char> swapped_;  // big-endian hosts only
};

// A whole log's columns (each of `rows` values) in full blocks and one partial last block.
void insert_sample_columns(BlockInserter& blocks, const std::vector<std::vector<double>>& columns, std::size_t rows);

// Every channel of a run, columns[position] in k order. A channel whose blocks leave a gap or
// overlap, or that is longer or shorter than the others, is a damaged file: runtime_error
// naming the run, the channel and the row.
std::vector<std::vector<double>> read_sample_columns(sql::Connection& db, std::int64_t run_no, const std::string& id,
                                                     const std::vector<std::string>& channels);

// Rows stored for a run (those of its first channel).
std::int64_t stored_rows(sql::Connection& db, std::int64_t run_no);

// Schema 1 to 2, inside the migration's transaction: every run's rows of `samples` and
// `sample_extras` become blocks, then those tables and their views are dropped.
struct BlockMigration {
  std::int64_t runs = 0, rows = 0;
};
BlockMigration move_row_samples_to_blocks(sql::Connection& db);

}  // namespace pneuforce::db
