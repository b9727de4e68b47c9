// The thin layer between the run database and the builder, on a real Store in a temp file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "fixtures.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/reports/store_reader.hpp"

namespace pneuforce::reports {
namespace {

namespace fs = std::filesystem;

class StoreReader : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ =
        fs::temp_directory_path() /
        ("pneuforce-reports-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()) + ".db");
    store_ = db::Store::open(path_.string());
  }
  void TearDown() override {
    store_.reset();
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path_.string() + suffix);
  }
  std::string put(const RunData& run, const std::vector<db::LineageRecord>& parents = {}) {
    return testing::store_run(*store_, run, parents);
  }

  fs::path path_;
  std::unique_ptr<db::Store> store_;
};

TEST_F(StoreReader, ReadsEveryPartOfARun) {
  const auto ident = put(testing::make_identification_run("unused", 50));
  const auto sim =
      put(testing::make_closed_loop_run("unused", db::RunKind::simulation, 120, true, 1.0), {{ident, "plant"}});
  const auto run = load_run_data(*store_, ident.substr(0, ident.size() - 1));
  EXPECT_EQ(run.info.id, ident);
  EXPECT_EQ(run.info.kind, db::RunKind::identification);
  EXPECT_EQ(run.parameters.size(), 5u);
  EXPECT_EQ(run.metrics.size(), 4u);
  EXPECT_EQ(run.artifacts.size(), 2u);
  const auto closed = load_run_data(*store_, sim);
  ASSERT_EQ(closed.parents.size(), 1u);
  EXPECT_EQ(closed.parents[0].parent_id, ident);
  EXPECT_EQ(closed.parents[0].role, "plant");
  EXPECT_EQ(closed.samples.rows(), 120u);
  ASSERT_TRUE(closed.samples.column_index("lambda_2"));
  EXPECT_DOUBLE_EQ(closed.samples.column("f_ref")[0], 50.0);
  // And the page builds from what came back.
  ReportSummary summary;
  build_html_report({closed, run}, ReportOptions{}, &summary);
  EXPECT_EQ(summary.runs, 2u);
  EXPECT_GT(summary.charts, 10u);
}

TEST_F(StoreReader, UnknownRunIsAnInputErrorNamingIt) {
  try {
    load_run_data(*store_, "zz99");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run 'zz99': not found"), std::string::npos);
  }
}

TEST_F(StoreReader, RunNamedTwiceIsReadOnce) {
  const auto tune = put(testing::make_tuning_run("unused", 3));
  const auto deploy = put(testing::make_closed_loop_run("unused", db::RunKind::deployment, 10, false, 1.0));
  const auto runs = load_runs_data(*store_, {tune, deploy, tune});
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].info.id, tune);
  EXPECT_EQ(runs[1].info.id, deploy);
}

}  // namespace
}  // namespace pneuforce::reports
