#pragma once
// Inserting sample rows: the standard channels go to columns of `samples`, every other column
// to `sample_extras` at its position. Shared by whole-log imports and the streaming writer.
#include <cstdint>
#include <string>
#include <vector>

#include "sqlite.hpp"

namespace pneuforce::db {

// The standard channels, in the column order of the samples table.
const std::vector<std::string>& standard_channels();

class SampleRowInserter {
 public:
  // `columns` is the run's channel list in order; prepares the statements on `db`.
  SampleRowInserter(sql::Connection& db, std::int64_t run_no, const std::vector<std::string>& columns);
  // One row: values[c] for columns[c]. Must run inside a transaction to be fast.
  void insert(std::int64_t k, const double* values);
  // kBlockRows rows k0, k0+1, ... in one statement per table: a multi-row INSERT runs the
  // statement machinery once per block instead of once per row.
  static constexpr int kBlockRows = 32;
  void insert_block(std::int64_t k0, const double* const* rows);

 private:
  void bind_sample(sql::Statement& s, int& i, std::int64_t k, const double* values);
  std::int64_t run_no_;
  std::vector<std::size_t> standard_;  // column index of each present standard channel
  std::vector<std::size_t> extras_;    // column index of each extra
  sql::Statement* sample_ = nullptr;
  sql::Statement* extra_ = nullptr;
  sql::Statement* sample_block_ = nullptr;
  sql::Statement* extra_block_ = nullptr;
};

}  // namespace pneuforce::db
