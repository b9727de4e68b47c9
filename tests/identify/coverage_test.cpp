// The small version of the Monte Carlo study of docs/identification.md (identify_study): the
// mechanics-only identification of a simulated slide over independent noise seeds. The full
// study (30 seeds of 20 s) holds the bars; with 12 seeds of 8 s the sampling error of
// an empirical standard deviation is about 20 %, hence the wider bars here.
#include <iostream>

#include <gtest/gtest.h>

#include "pneuforce/identify/study.hpp"

namespace pneuforce::identify {
namespace {

TEST(IdentifyCoverage, MechanicsIntervalsMeanWhatTheySay) {
  StudyOptions o;
  o.study = StudyCase::mechanics;
  o.seeds = 12;
  o.duration_s = 8.0;
  const StudyResult r = run_study(o);
  std::cout << r.markdown("identify_study mechanics 12 8") << "\n";
  EXPECT_EQ(r.failed, 0) << r.failure_messages;
  EXPECT_EQ(r.iv_failed, 0) << "IDIM-IV: a simulation left the stroke or the iteration did not converge";
  ASSERT_EQ(r.rows.size(), 3u);
  for (const auto& row : r.rows) {
    EXPECT_GT(row.ratio, 0.5) << row.name << ": standard errors too small for the spread of the estimates";
    EXPECT_LT(row.ratio, 2.0) << row.name << ": standard errors too large for the spread of the estimates";
    EXPECT_GE(row.coverage, 0.75) << row.name;
    EXPECT_LT(std::abs(row.mean_estimate - row.truth), 3.0 * row.empirical_std) << row.name << ": biased";
    // The IDIM-LS cross-check on the same data: intervals of comparable width (its estimates
    // carry the errors-in-variables bias of the filtered regressors, docs/identification.md).
    EXPECT_GT(row.ls_mean_std_error, row.mean_std_error / 3.0) << row.name << ": LS standard errors";
    EXPECT_LT(row.ls_mean_std_error, row.mean_std_error * 3.0) << row.name << ": LS standard errors";
    EXPECT_LT(std::abs(row.ls_mean_estimate - row.truth), 0.01 * row.truth) << row.name << ": LS estimate";
    // IDIM-IV removes that bias (the filtered friction, instruments from the simulated model):
    // centred on the truth, intervals of comparable width, and within its errors of the
    // identification on most seeds.
    EXPECT_LT(std::abs(row.iv_mean_estimate - row.truth), 0.001 * row.truth) << row.name << ": IV estimate";
    EXPECT_GT(row.iv_mean_std_error, row.mean_std_error / 3.0) << row.name << ": IV standard errors";
    EXPECT_LT(row.iv_mean_std_error, row.mean_std_error * 3.0) << row.name << ": IV standard errors";
    EXPECT_GE(row.iv_agreement, 0.5) << row.name << ": IV and identification disagree";
  }
}

}  // namespace
}  // namespace pneuforce::identify
