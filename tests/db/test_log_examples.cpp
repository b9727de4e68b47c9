// The worked examples of docs/log-profiles.md, imported as the page runs them: the LabVIEW-style
// CSV and the MATLAB v7.3 file are the same simulated log, so what the two imports store must
// agree to within what resampling the CSV's jittered rows is reported to have changed.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "db_test_util.hpp"
#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::db {
namespace {

using testing_support::TempDir;

const std::string kExamples = std::string(PNEUFORCE_SOURCE_DIR) + "/docs/examples/";

double metric(Store& store, const std::string& id, const std::string& key) {
  for (const auto& m : store.metrics(id))
    if (m.scenario == "import" && m.key == key) return m.value;
  ADD_FAILURE() << "no metric import/" << key;
  return NAN;
}

TEST(LogExamples, BothWorkedExamplesImportAndAgree) {
  TempDir dir;
  auto store = Store::open(dir.file("runs.db"));
  const LogProfile labview = load_log_profile(kExamples + "labview-bench2.toml");
  const LogProfile mat = load_log_profile(kExamples + "bench3-mat.toml");
  const auto csv_runs = import_log_file(*store, kExamples + "labview-bench2.csv", &labview);
  const auto mat_runs = import_log_file(*store, kExamples + "bench3.mat", &mat);
  ASSERT_EQ(csv_runs.size(), 1u);
  ASSERT_EQ(mat_runs.size(), 1u);
  EXPECT_EQ(csv_runs[0].rows, 1000u);
  EXPECT_EQ(mat_runs[0].rows, 1000u);

  const RigLog a = store->samples(csv_runs[0].id);
  const RigLog b = store->samples(mat_runs[0].id);
  EXPECT_EQ(a.meta("rig").value(), "bench-2");
  EXPECT_EQ(b.meta("rig").value(), "bench-3");
  EXPECT_EQ(b.meta("operator").value(), "J. Doe");  // from the file's struct `info`
  for (const RigLog* log : {&a, &b}) {
    EXPECT_EQ(log->meta("payload_kg").value(), "2");
    EXPECT_EQ(log->meta("sample_period_s").value(), "0.001");
  }
  EXPECT_EQ(metric(*store, csv_runs[0].id, "resampled"), 1.0);
  EXPECT_EQ(metric(*store, mat_runs[0].id, "resampled"), 0.0);
  const double std_s = metric(*store, csv_runs[0].id, "jitter_std_s");
  EXPECT_GT(std_s, 30e-6);  // +-50 us uniform on each timestamp: 41 us on the steps
  EXPECT_LT(std_s, 50e-6);
  const auto raw = store->artifact(csv_runs[0].id, "raw-times.csv");
  ASSERT_TRUE(raw);
  EXPECT_EQ(raw->content.substr(0, 4), "t_s\n");
  EXPECT_FALSE(store->artifact(mat_runs[0].id, "raw-times.csv"));

  for (const char* c : {"p1", "p2", "x", "f"}) {
    const double bound = metric(*store, csv_runs[0].id, std::string("change_max_") + c);
    double worst = 0.0;
    for (std::size_t k = 0; k < a.rows(); ++k) worst = std::max(worst, std::abs(a.column(c)[k] - b.column(c)[k]));
    // The CSV prints 9 decimals of bar and 6 of mm: 1e-4 Pa and 1e-9 m of rounding besides.
    EXPECT_LE(worst, bound * 1.05 + 1e-3) << c;
  }
}

}  // namespace
}  // namespace pneuforce::db
