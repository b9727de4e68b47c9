// Samples stored as blocks (schema version 2): bit-exact round trips through whole-log imports
// and the streaming writer, the partial last block, empty sample sets, a version-1 database
// (one row per sample) migrated on open, a failed store that leaves nothing behind, and damaged
// blocks refused on reading.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include "db_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::db {
namespace {

using ::testing::HasSubstr;
using testing_support::file_bytes;
using testing_support::TempDir;

constexpr std::size_t kBlock = 1024;  // db/src/sample_blocks.hpp kBlockRows

// Plain SQL on the file, from outside the store (another connection).
void exec_sql(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

std::vector<std::int64_t> query_integers(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::vector<std::int64_t> out;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) return out;
  sqlite3_stmt* s = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr) == SQLITE_OK)
    while (sqlite3_step(s) == SQLITE_ROW) out.push_back(sqlite3_column_int64(s, 0));
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

std::int64_t query_integer(const std::string& path, const std::string& sql) {
  const auto v = query_integers(path, sql);
  return v.empty() ? -1 : v.front();
}

// Values that a text or REAL round trip would bend: -0, a NaN with a payload, infinities,
// subnormals, the extremes, and thirds that need all 17 digits.
double awkward(std::size_t c, std::size_t k) {
  switch ((k + c) % 11) {
    case 0:
      return -0.0;
    case 1:
      return std::bit_cast<double>(std::uint64_t{0x7ff8000000000000} | (k + 1));  // quiet NaN, payload k+1
    case 2:
      return -std::numeric_limits<double>::infinity();
    case 3:
      return std::numeric_limits<double>::denorm_min() * static_cast<double>(k + 1);
    case 4:
      return std::numeric_limits<double>::max();
    case 5:
      return -std::numeric_limits<double>::min();
    default:
      return static_cast<double>(k) / 3.0 + static_cast<double>(c) * 1e-300;
  }
}

RigLog awkward_log(const std::vector<std::string>& columns, std::size_t rows) {
  RigLog log;
  log.set_meta("rig", "blocks");
  for (const auto& name : columns) log.add_column(name);
  for (std::size_t c = 0; c < columns.size(); ++c)
    for (std::size_t k = 0; k < rows; ++k) log.data[c].push_back(awkward(c, k));
  return log;
}

// Equal bit for bit (EXPECT_EQ on doubles would fail on NaN and pass -0 == 0).
void expect_same_bits(const RigLog& back, const RigLog& log) {
  ASSERT_EQ(back.columns, log.columns);
  ASSERT_EQ(back.data.size(), log.data.size());
  for (std::size_t c = 0; c < log.data.size(); ++c) {
    ASSERT_EQ(back.data[c].size(), log.data[c].size()) << log.columns[c];
    for (std::size_t k = 0; k < log.data[c].size(); ++k)
      ASSERT_EQ(std::bit_cast<std::uint64_t>(back.data[c][k]), std::bit_cast<std::uint64_t>(log.data[c][k]))
          << log.columns[c] << " row " << k;
  }
}

const std::vector<std::string> kColumns = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "valve_temp"};

class SampleBlocksTest : public ::testing::Test {
 protected:
  TempDir dir;
  std::string path = dir.file("runs.db");
  std::unique_ptr<Store> store = Store::open(path);
  std::string new_run(const std::string& name) { return store->create_run({RunKind::deployment, name, "{}", {}, ""}); }
};

TEST_F(SampleBlocksTest, WholeLogsRoundTripBitExactAtEveryBlockBoundary) {
  for (const std::size_t rows : {std::size_t{1}, kBlock - 1, kBlock, kBlock + 1, 2 * kBlock + 17}) {
    const std::string id = new_run("rows-" + std::to_string(rows));
    const RigLog log = awkward_log(kColumns, rows);
    store->add_samples(id, log);
    expect_same_bits(store->samples(id), log);
    EXPECT_EQ(store->sample_count(id), static_cast<std::int64_t>(rows));
    EXPECT_EQ(store->samples(id).metadata, log.metadata);
    // Full blocks, then one partial block at the end.
    const auto sizes =
        query_integers(path, "SELECT n FROM sample_blocks b JOIN runs r ON r.run_no = b.run_no WHERE r.id = '" + id +
                                 "' AND channel = 0 ORDER BY k0");
    ASSERT_EQ(sizes.size(), (rows + kBlock - 1) / kBlock) << rows;
    for (std::size_t i = 0; i + 1 < sizes.size(); ++i) EXPECT_EQ(sizes[i], static_cast<std::int64_t>(kBlock));
    EXPECT_EQ(sizes.back(), static_cast<std::int64_t>(rows % kBlock == 0 ? kBlock : rows % kBlock));
  }
}

TEST_F(SampleBlocksTest, AnEmptySampleSetKeepsItsColumns) {
  const std::string id = new_run("empty");
  RigLog log;
  for (const auto& name : kColumns) log.add_column(name);
  store->add_samples(id, log);
  const RigLog back = store->samples(id);
  EXPECT_EQ(back.columns, kColumns);
  EXPECT_EQ(back.rows(), 0u);
  EXPECT_EQ(store->sample_count(id), 0);
  EXPECT_EQ(query_integer(path, "SELECT count(*) FROM sample_blocks"), 0);
  // A writer opened and closed without a row: likewise.
  const std::string streamed = new_run("streamed-empty");
  store->open_sample_writer(streamed, kColumns)->flush();
  EXPECT_EQ(store->samples(streamed).columns, kColumns);
  EXPECT_EQ(store->samples(streamed).rows(), 0u);
}

TEST_F(SampleBlocksTest, StreamedRowsEndInFullBlocksAndReadBackBitExact) {
  const std::string id = new_run("stream");
  const std::size_t rows = 2 * kBlock + 500;
  const RigLog log = awkward_log(kColumns, rows);
  auto writer = store->open_sample_writer(id, kColumns, 4096);
  std::vector<double> row(kColumns.size());
  for (std::size_t k = 0; k < rows; ++k) {
    for (std::size_t c = 0; c < kColumns.size(); ++c) row[c] = log.data[c][k];
    ASSERT_TRUE(writer->push(row.data()));
    // Commits every 100 rows, as a rig's writer does every few ms: the open block is stored
    // piecewise and then replaced by a full one.
    if (k % 100 == 99) {
      writer->flush();
      EXPECT_EQ(store->sample_count(id), static_cast<std::int64_t>(k + 1));
      if (k == 1099) expect_same_bits(store->samples(id), awkward_log(kColumns, 1100));
    }
  }
  writer->flush();
  EXPECT_EQ(writer->rows_committed(), rows);
  expect_same_bits(store->samples(id), log);
  const auto sizes = query_integers(path, "SELECT n FROM sample_blocks WHERE channel = 0 ORDER BY k0");
  ASSERT_GE(sizes.size(), 3u);
  EXPECT_EQ(sizes[0], static_cast<std::int64_t>(kBlock));
  EXPECT_EQ(sizes[1], static_cast<std::int64_t>(kBlock));
  std::int64_t total = 0;
  for (const auto n : sizes) total += n;
  EXPECT_EQ(total, static_cast<std::int64_t>(rows));
  // Every channel has the same blocks.
  EXPECT_EQ(query_integer(path, "SELECT count(*) FROM sample_blocks"),
            static_cast<std::int64_t>(sizes.size() * kColumns.size()));
}

TEST_F(SampleBlocksTest, AFailedImportStoresNothing) {
  // Storing fails half way through the blocks (a trigger stands in for a full disk): the run,
  // its channels, metadata and every block already written are rolled back.
  exec_sql(path,
           "CREATE TRIGGER fail_late AFTER INSERT ON sample_blocks WHEN NEW.channel = 3 AND NEW.k0 >= 2048 "
           "BEGIN SELECT RAISE(ABORT, 'disk full (test)'); END;");
  const RigLog log = awkward_log(kColumns, 5000);
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = "doomed";
  try {
    store->import_rig_log(log, run);
    ADD_FAILURE() << "expected the import to fail";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("disk full (test)"));
  }
  EXPECT_TRUE(store->list_runs({}).empty());
  for (const char* table : {"runs", "channels", "log_metadata", "sample_blocks"})
    EXPECT_EQ(query_integer(path, std::string("SELECT count(*) FROM ") + table), 0) << table;
}

TEST_F(SampleBlocksTest, AnImportWithItsMetricsAndArtifactsIsOneTransaction) {
  const RigLog log = awkward_log(kColumns, 3000);
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = "whole";
  const std::vector<MetricRecord> metrics = {{"import", "jitter_std_s", 2.9e-5}, {"import", "resampled", 1.0}};
  const std::vector<ArtifactRecord> artifacts = {{"raw-times.csv", "text/csv", std::string(100000, '7')}};
  const std::string id = store->import_rig_log(log, run, metrics, artifacts);
  expect_same_bits(store->samples(id), log);
  ASSERT_EQ(store->metrics(id).size(), 2u);
  EXPECT_EQ(store->metrics(id)[0].value, 2.9e-5);
  EXPECT_EQ(store->artifact(id, "raw-times.csv")->content, artifacts[0].content);
  EXPECT_EQ(store->find_run(id)->status, RunStatus::finished);
  // The artifact, stored last, fails: the run, its samples and metrics go with it.
  exec_sql(path,
           "CREATE TRIGGER fail_art BEFORE INSERT ON artifacts BEGIN SELECT RAISE(ABORT, 'disk full (test)'); END;");
  EXPECT_THROW(store->import_rig_log(log, run, metrics, artifacts), std::runtime_error);
  EXPECT_EQ(store->list_runs({}).size(), 1u);
  EXPECT_EQ(query_integer(path, "SELECT count(*) FROM metrics"), 2);
  EXPECT_EQ(query_integer(path, "SELECT count(DISTINCT run_no) FROM sample_blocks"), 1);
}

TEST_F(SampleBlocksTest, AWriterThatFailsKeepsEveryCommittedRow) {
  exec_sql(path,
           "CREATE TRIGGER fail_late AFTER INSERT ON sample_blocks WHEN NEW.k0 + NEW.n > 1500 "
           "BEGIN SELECT RAISE(ABORT, 'disk full (test)'); END;");
  const std::string id = new_run("failing");
  const RigLog log = awkward_log(kColumns, 2000);
  auto writer = store->open_sample_writer(id, kColumns, 4096);
  std::vector<double> row(kColumns.size());
  bool failed = false;
  for (std::size_t k = 0; k < 2000; ++k) {
    for (std::size_t c = 0; c < kColumns.size(); ++c) row[c] = log.data[c][k];
    writer->push(row.data());
    if (k % 250 == 249) try {
        writer->flush();
      } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr("disk full (test)"));
        failed = true;
      }
  }
  EXPECT_TRUE(failed);
  EXPECT_EQ(writer->rows_committed(), 1500u);
  writer.reset();
  expect_same_bits(store->samples(id), awkward_log(kColumns, 1500));
}

TEST_F(SampleBlocksTest, AGapInTheBlocksIsRefusedOnReading) {
  const std::string id = new_run("damaged");
  store->add_samples(id, awkward_log(kColumns, 3 * kBlock));
  exec_sql(path, "DELETE FROM sample_blocks WHERE channel = 2 AND k0 = 1024");
  try {
    store->samples(id);
    ADD_FAILURE() << "expected a damaged-samples error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("channel 'u2': a block starts at row 2048 where row 1024 was expected"));
    EXPECT_THAT(e.what(), HasSubstr("damaged"));
  }
}

TEST_F(SampleBlocksTest, DeletingARunDeletesItsBlocks) {
  const std::string keep = new_run("keep"), drop = new_run("drop");
  store->add_samples(keep, awkward_log(kColumns, 1500));
  store->add_samples(drop, awkward_log(kColumns, 1500));
  store->finish_run(keep, RunStatus::finished);
  store->finish_run(drop, RunStatus::finished);
  store->delete_run(drop, false);
  EXPECT_EQ(query_integer(path, "SELECT count(*) FROM sample_blocks"), static_cast<std::int64_t>(2 * kColumns.size()));
  expect_same_bits(store->samples(keep), awkward_log(kColumns, 1500));
}

// A database written by pneuforce before blocks (schema version 1): opened, its samples are
// moved into blocks once, with one line saying so; they read back as version 1 read them.
TEST(SampleBlocksMigration, AVersionOneDatabaseIsMigratedOnOpenAndReadsAsBefore) {
  TempDir dir;
  const std::string path = dir.file("old.db");
  const std::string dump = file_bytes(std::string(PNEUFORCE_SOURCE_DIR) + "/tests/db/data/schema-v1.sql");
  ASSERT_FALSE(dump.empty());
  exec_sql(path, dump);
  ASSERT_EQ(query_integer(path, "PRAGMA user_version"), 1);
  ASSERT_EQ(query_integer(path, "SELECT count(*) FROM samples"), 6);

  ::testing::internal::CaptureStderr();
  auto store = Store::open(path);
  const std::string said = ::testing::internal::GetCapturedStderr();
  EXPECT_THAT(said, HasSubstr(path + ": schema version 1 -> 2: moved the samples of 2 runs (6 rows)"));

  EXPECT_EQ(query_integer(path, "PRAGMA user_version"), 2);
  EXPECT_EQ(query_integer(path,
                          "SELECT count(*) FROM sqlite_schema WHERE name IN "
                          "('samples', 'sample_extras', 'run_samples', 'run_extras')"),
            0);

  const RigLog a = store->samples("vzaj4d5q");
  EXPECT_EQ(a.columns, (std::vector<std::string>{"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "valve_temp"}));
  EXPECT_EQ(a.meta("operator").value_or(""), "ada lovelace");
  ASSERT_EQ(a.rows(), 4u);
  EXPECT_EQ(a.data[3], (std::vector<double>{334231.2, 334400.0, 334500.0, 334600.0}));
  EXPECT_EQ(a.data[4][1], 299870.0);
  EXPECT_TRUE(std::isnan(a.data[4][2]));  // NULL in version 1
  EXPECT_EQ(a.data[6][3], 50.3);
  EXPECT_EQ(a.data[8][0], 301.5);
  EXPECT_TRUE(std::isnan(a.data[8][1]));  // the extra row version 1 did not have
  EXPECT_EQ(a.data[8][3], 301.0);
  EXPECT_EQ(store->sample_count("vzaj4d5q"), 4);

  const RigLog b = store->samples("zcefcrzv");
  EXPECT_EQ(b.columns, (std::vector<std::string>{"x", "t", "u1", "u2", "p1", "p2", "f"}));
  EXPECT_EQ(b.data[0], (std::vector<double>{0.01, 0.02}));
  EXPECT_EQ(b.data[6], (std::vector<double>{0.1, 0.2}));

  // Migrated once: opening again says nothing and changes nothing.
  store.reset();
  EXPECT_EQ(query_integer(path, "SELECT count(*) FROM sample_blocks"), 9 + 7);  // one block per channel
  ::testing::internal::CaptureStderr();
  store = Store::open(path);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(store->samples("zcefcrzv").data, b.data);
}

}  // namespace
}  // namespace pneuforce::db
