// The strict rig-log reader: every malformed log of docs/rig-log.md is refused at its position, and
// a good log survives write -> read with every value and metadata key.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/rig_log.hpp"
#include "rig_log_samples.hpp"

namespace pneuforce::db {
namespace {

using testing_support::good_log_text;
using testing_support::malformed_logs;

TEST(RigLogRead, ReadsTheSpecExample) {
  const RigLog log = rig_log_from_string(good_log_text(), "ok.csv");
  ASSERT_EQ(log.rows(), 3u);
  EXPECT_EQ(log.columns.size(), 9u);
  EXPECT_EQ(log.meta("rig").value(), "reference-sim");
  EXPECT_EQ(log.meta("operator").value(), "ada lovelace");  // unknown keys kept
  EXPECT_EQ(log.metadata.front().first, "rig");
  EXPECT_EQ(log.metadata.back().first, "operator");
  EXPECT_DOUBLE_EQ(log.column("p1")[1], 334400.0);
  EXPECT_DOUBLE_EQ(log.column("valve_temp")[2], 301.5);  // extras kept
  EXPECT_DOUBLE_EQ(log.column("t")[2], 0.002);
}

TEST(RigLogRead, ColumnsInAnyOrderAndMedianStepWithoutPeriod) {
  const std::string text =
      "# pneuforce rig log 1\n# rig: bench-2\nf,x,p2,p1,u2,u1,t\n"
      "50,0.045,300000,334231.2,0,0,10.000\n50.1,0.045,299870,334400,-0.01,0.01,10.002\n"
      "50.2,0.045,299870,334400,-0.01,0.01,10.004\n";
  const RigLog log = rig_log_from_string(text, "any-order.csv");
  EXPECT_EQ(log.columns.front(), "f");
  EXPECT_DOUBLE_EQ(log.column("t")[2], 10.004);
  EXPECT_DOUBLE_EQ(log.column("u2")[1], -0.01);
}

TEST(RigLogRead, WriteThenReadReproducesEveryValueAndKey) {
  RigLog log;
  log.set_meta("rig", "reference-sim");
  log.set_meta("sample_period_s", "0.001");
  log.set_meta("zzz_unknown", "kept: with a colon");
  const char* names[] = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "extra"};
  for (const char* n : names) log.add_column(n);
  for (int k = 0; k < 1000; ++k) {
    const double t = k * 0.001;
    const double row[] = {t,
                          0.3 * std::sin(t * 7.1),
                          -0.3 * std::sin(t * 7.1),
                          3e5 + 1e5 * std::cos(t) / 3.0,
                          3e5 + 1.0 / 7.0,
                          0.045 + 1e-7 * k,
                          50.0 + std::sqrt(2.0) * k,
                          1.0 / 3.0,
                          -1e-300};
    for (std::size_t c = 0; c < 9; ++c) log.data[c].push_back(row[c]);
  }
  const RigLog back = rig_log_from_string(rig_log_to_string(log), "round.csv");
  EXPECT_EQ(back.metadata, log.metadata);
  EXPECT_EQ(back.columns, log.columns);
  ASSERT_EQ(back.data.size(), log.data.size());
  for (std::size_t c = 0; c < log.data.size(); ++c) EXPECT_EQ(back.data[c], log.data[c]) << log.columns[c];
}

TEST(RigLogRead, EveryMalformedLogIsRefusedAtItsPosition) {
  for (const auto& bad : malformed_logs()) {
    try {
      rig_log_from_string(bad.text, "bad.csv");
      ADD_FAILURE() << bad.what << ": accepted";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(bad.position, 0), 0u) << bad.what << ": " << message;
      EXPECT_NE(message.find(bad.expected), std::string::npos) << bad.what << ": " << message;
    }
  }
}

TEST(RigLogRead, MissingFileNamesThePath) {
  try {
    read_rig_log("/nonexistent/dir/log.csv");
    FAIL() << "accepted a missing file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/log.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace pneuforce::db
