// The streaming writer: push() is the 1 kHz loop's call, so it must allocate nothing and never
// wait; the writer thread commits on its own, at least every 100 ms; a full ring drops and says so.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "db_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::db {
namespace {

using testing_support::TempDir;

class SampleWriterTest : public ::testing::Test {
 protected:
  TempDir dir;
  std::unique_ptr<Store> store = Store::open(dir.file("runs.db"));
  std::string id = store->create_run({RunKind::deployment, "rig", "{}", {}, ""});
  const std::vector<std::string> columns = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "s_extra"};
};

TEST_F(SampleWriterTest, PushAllocatesNothing) {
  auto writer = store->open_sample_writer(id, columns, 4096);
  double row[9] = {0, 0.1, -0.1, 3e5, 2e5, 0.04, 50, 50, 1};
  {
    testing::AllocationScope scope;
    for (int k = 0; k < 2000; ++k) {
      row[0] = k * 1e-3;
      ASSERT_TRUE(writer->push(row));
    }
    EXPECT_EQ(scope.allocations(), 0u);
  }
  writer->flush();
  EXPECT_EQ(writer->rows_committed(), 2000u);
  const RigLog log = store->samples(id);
  ASSERT_EQ(log.rows(), 2000u);
  EXPECT_DOUBLE_EQ(log.column("t")[1999], 1.999);
  EXPECT_DOUBLE_EQ(log.column("s_extra")[5], 1.0);
}

TEST_F(SampleWriterTest, CommitsWithoutBeingAskedWithin100ms) {
  auto writer = store->open_sample_writer(id, columns);
  const double row[9] = {0, 0, 0, 1, 1, 0, 0, 0, 0};
  for (int k = 0; k < 50; ++k) writer->push(row);
  const auto start = std::chrono::steady_clock::now();
  while (writer->rows_committed() < 50 && std::chrono::steady_clock::now() - start < std::chrono::seconds(2))
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(writer->rows_committed(), 50u);
  // The writer wakes every 20 ms; 100 ms leaves room for a loaded 2-core machine.
  EXPECT_LT(waited, std::chrono::milliseconds(100));
  EXPECT_EQ(store->sample_count(id), 50);  // visible to another connection, i.e. committed
}

TEST_F(SampleWriterTest, FullRingDropsCountsAndRecordsIt) {
  auto writer = store->open_sample_writer(id, columns, 8);
  const double row[9] = {0, 0, 0, 1, 1, 0, 0, 0, 0};
  int accepted = 0;
  // Faster than any disk: with 8 slots some pushes must find the ring full.
  for (int k = 0; k < 100000; ++k) accepted += writer->push(row) ? 1 : 0;
  writer->flush();
  EXPECT_GT(writer->rows_dropped(), 0u);
  EXPECT_EQ(writer->rows_committed() + writer->rows_dropped(), 100000u);
  EXPECT_EQ(store->sample_count(id), accepted);
  writer.reset();  // the final count is written by the last commit before the writer stops
  const auto tags = store->tags(id);
  ASSERT_FALSE(tags.empty());
  EXPECT_EQ(tags.front().first, "samples_dropped");
  EXPECT_EQ(tags.front().second, std::to_string(100000 - accepted));
}

TEST_F(SampleWriterTest, ASecondSampleSetForOneRunIsRefused) {
  auto writer = store->open_sample_writer(id, columns);
  EXPECT_THROW(store->open_sample_writer(id, columns), InputError);
  EXPECT_THROW(store->open_sample_writer("zzzzzzzz", columns), InputError);
}

TEST_F(SampleWriterTest, StreamedAndWholeLogSamplesReadBackAlike) {
  RigLog log;
  for (const auto& c : columns) log.add_column(c);
  auto writer = store->open_sample_writer(id, columns);
  for (int k = 0; k < 300; ++k) {
    double row[9];
    for (int c = 0; c < 9; ++c) {
      row[c] = k * 0.001 + c * 1.0 / 3.0 + 1.0;
      log.data[static_cast<std::size_t>(c)].push_back(row[c]);
    }
    writer->push(row);
  }
  writer->flush();
  const std::string other = store->create_run({RunKind::deployment, "rig-2", "{}", {}, ""});
  store->add_samples(other, log);
  EXPECT_EQ(store->samples(id).data, log.data);
  EXPECT_EQ(store->samples(other).data, log.data);
}

}  // namespace
}  // namespace pneuforce::db
