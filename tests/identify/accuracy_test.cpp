// The evidence of issue 5 on a case small enough for CI: simulated-rig logs (noise,
// quantization, valve lag and deadband) from a truth 30 % away from the start values.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"
#include "pneuforce/identify/study.hpp"

namespace pneuforce::identify {
namespace {

using plant::ParamId;

db::RigLog experiment(const std::string& design, double duration_s, double payload_kg, std::uint64_t seed,
                      const plant::Params& truth) {
  ExperimentOptions o;
  o.design = design;
  o.duration_s = duration_s;
  o.payload_kg = payload_kg;
  o.seed = seed;
  o.truth = truth;
  ExperimentResult r = run_experiment(o);
  EXPECT_TRUE(r.ok) << design << ": " << r.failure;
  r.log.set_meta("source", design + "-" + std::to_string(seed));
  return r.log;
}

TEST(IdentifyAccuracy, RecoversAFarTruthWithHonestIntervals) {
  const plant::Params truth = far_truth();
  const std::vector<db::RigLog> estimation = {experiment("multisine", 6.0, 0.0, 11, truth),
                                              experiment("random-steps", 6.0, 3.0, 12, truth),
                                              experiment("chirp", 6.0, 0.0, 13, truth)};
  const std::vector<db::RigLog> validation = {experiment("multisine", 5.0, 1.0, 14, truth)};
  IdentifyOptions options;
  options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.max_iterations = 60;
  std::vector<ProgressEvent> progress;
  options.progress = [&](const ProgressEvent& e) { progress.push_back(e); };
  std::string why;
  ASSERT_TRUE(options.IsValid(&why)) << why;
  const IdentifyResult r = identify(estimation, validation, options);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().stage, Stage::joint);
  EXPECT_LT(progress.back().cost, progress.front().cost);

  std::cout << r.summary.FullReport().substr(0, 4000) << "\n";
  int free = 0, covered = 0;
  for (const auto& e : r.estimates) {
    if (e.fixed) continue;
    ++free;
    const double t = truth[e.id];
    ASSERT_GE(std::abs(t - e.start) / e.start, 0.299) << e.name << " starts too near the truth for this test";
    const bool loose = e.id == ParamId::static_n || e.id == ParamId::stribeck_mps || e.id == ParamId::critical_ratio ||
                       e.id == ParamId::polytropic_n;
    // Since the force samples on the sensor's rail are dropped (issue 14), every estimate of
    // this case is within 0.03 % of the truth (before: 0.23 %, static and Stribeck 20 % bars).
    EXPECT_NEAR(e.estimate, t, (loose ? 0.02 : 0.005) * t) << e.name;
    covered += (t >= e.ci_low && t <= e.ci_high) ? 1 : 0;
  }
  EXPECT_EQ(free, 13);
  // With white residuals the intervals are 5-20x narrower than before; in the Monte Carlo study
  // they hold the truth 89-100 % of the time per parameter where the fit found the main minimum
  // (docs/identification.md). For 13 calibrated 95 % intervals P(at least 10 cover) = 0.997
  // while P(at least 12) = 0.86: this case covers 10 (mass 2.7 standard errors off, at 0.02 %).
  EXPECT_GE(covered, 10) << r.summary.FullReport();
  EXPECT_TRUE(r.summary.undetermined.empty());
  EXPECT_FALSE(r.summary.above_noise) << r.summary.above_noise_line;
  EXPECT_LT(r.summary.worst_variance_factor, kAboveNoiseFactor);
  EXPECT_EQ(r.summary.BriefReport().find("ABOVE ITS NOISE"), std::string::npos);

  ASSERT_EQ(r.summary.fits.size(), 4u);
  const LogFit& val = r.summary.fits.back();
  EXPECT_EQ(val.role, "validation");
  ASSERT_TRUE(val.simulated_ok);
  EXPECT_GE(val.channels.front().fit_percent, 95.0) << "validation force fit";
  // The covariance is of the free parameters, symmetric and positive on its diagonal.
  ASSERT_EQ(r.covariance.rows(), free);
  for (int i = 0; i < free; ++i) {
    EXPECT_GT(r.covariance(i, i), 0.0);
    for (int j = 0; j < free; ++j) {
      EXPECT_EQ(r.covariance(i, j), r.covariance(j, i));
      EXPECT_LE(std::abs(r.correlation(i, j)), 1.0 + 1e-9);
    }
  }
}

// One seed of the Monte Carlo study (docs/identification.md, "The default three-stage fit: Monte
// Carlo"): its three 6 s logs and its default configuration, the polytropic index started at 1.04.
IdentifyResult study_fit(std::uint64_t seed, const plant::Params& truth,
                         bool friction_restart = IdentifyOptions{}.friction_restart) {
  IdentifyOptions options;
  options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.friction_restart = friction_restart;
  return identify(joint_study_logs(truth, 6.0, seed), {}, options);
}

// Seed 1: its random-steps log drives the force beyond the sensor's 500 N. Fitted as if those
// samples were the force, static_n came out 3.5 % low, stribeck_mps 28 % high and the stiffness
// 0.3 % low; with them dropped every estimate is within 0.1 % of the truth.
TEST(IdentifyAccuracy, ForceSamplesOnTheSensorRailDoNotBendTheFit) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(1, truth);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  for (const auto& e : r.estimates) {
    if (e.fixed) continue;
    const double tol = e.id == ParamId::stribeck_mps ? 0.03 : e.id == ParamId::static_n ? 0.005 : 0.002;
    EXPECT_NEAR(e.estimate, truth[e.id], tol * truth[e.id]) << e.name;
  }
}

// Seed 2: after the coarse level four segments sit where their simulations miss
// the data by 10-20 noise sigmas; restarted from their neighbours' simulated ends, the level's
// cost drops by a factor of 9 (186801 -> 21257 measured).
TEST(IdentifyAccuracy, SegmentRepairRestartsSegmentsStuckInTheirOwnMinimum) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(2, truth);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  int kept = 0;
  for (const auto& st : r.summary.stages)
    if (st.method.find("segment repair") != std::string::npos && st.method.find("kept") != std::string::npos) ++kept;
  EXPECT_GE(kept, 1) << r.summary.FullReport();
}

// The low-speed friction of the truth's minimum (static within 0.5 %, Stribeck within 3 %) and
// white residuals there.
void expect_main_friction_minimum(const IdentifyResult& r, const plant::Params& truth) {
  for (const auto& e : r.estimates) {
    if (e.id == ParamId::static_n) {
      EXPECT_NEAR(e.estimate, truth[e.id], 0.005 * truth[e.id]);
    }
    if (e.id == ParamId::stribeck_mps) {
      EXPECT_NEAR(e.estimate, truth[e.id], 0.03 * truth[e.id]);
    }
  }
  EXPECT_LT(r.summary.residual_correlation_samples, 2.0) << "white residuals in the main minimum";
  EXPECT_FALSE(r.summary.above_noise) << r.summary.above_noise_line;
}

// Seed 6 on 4 s logs without the friction restart: the joint stage converges in the second
// friction minimum (measured: the encoder's residual variance 2.81 times its noise variance,
// correlation time 12; with the restart 0.75 and 1.0). A converged fit that far above its
// noise is flagged, not reported as a plain success.
TEST(IdentifyAccuracy, AFitStuckInTheSecondFrictionMinimumIsFlaggedAboveItsNoise) {
  IdentifyOptions options;
  options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.friction_restart = false;
  const IdentifyResult r = identify(joint_study_logs(far_truth(), 4.0, 6), {}, options);
  ASSERT_TRUE(r.summary.ok) << r.summary.message;
  EXPECT_TRUE(r.summary.above_noise) << r.summary.FullReport();
  EXPECT_GT(r.summary.worst_variance_factor, kAboveNoiseFactor);
  EXPECT_EQ(r.summary.worst_variance_channel, "joint x");
  EXPECT_NE(r.summary.above_noise_line.find("joint x residual variance"), std::string::npos);
  EXPECT_NE(r.summary.above_noise_line.find("times its noise variance"), std::string::npos);
  const std::string brief = r.summary.BriefReport();
  EXPECT_NE(brief.find("CONVERGED ABOVE ITS NOISE"), std::string::npos) << brief;
  EXPECT_NE(brief.find(r.summary.above_noise_line), std::string::npos) << brief;
  EXPECT_NE(r.summary.FullReport().find(r.summary.above_noise_line), std::string::npos);
}

// Seed 6: the joint stage ends in the second minimum of the low-speed friction (static_n 31.33 N,
// stribeck_mps 0.0166 m/s against 32.5 and 0.013) with coloured residuals (correlation time
// 11.7 samples); the friction restart finds the main one (measured 32.505 N, 0.012994 m/s,
// correlation time 1.0, both when the restart reran the whole joint stage and now that it
// solves the full level again from the estimate with the friction moved).
TEST(IdentifyAccuracy, FrictionRestartLeavesTheSecondFrictionMinimum) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(6, truth, true);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  int kept = 0;
  for (const auto& st : r.summary.stages)
    if (st.method.find("friction restart") != std::string::npos && st.method.find(", kept") != std::string::npos)
      ++kept;
  EXPECT_GE(kept, 1) << r.summary.FullReport();
  expect_main_friction_minimum(r, truth);
}

// Seed 60: the joint stage ends with static_n at its lower bound 0 (cost 1.797e6 against 3e4 on
// the other seeds, correlation time 21.7), where a factor moves nothing; the restart moves a pair
// at a bound from its start values instead (measured 1.7976e6 -> 65075 -> 32861.7, static
// 32.5088 N, Stribeck 0.012982 m/s, correlation time 1.0).
TEST(IdentifyAccuracy, FrictionRestartMovesAPairAtItsBoundFromItsStart) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(60, truth);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  expect_main_friction_minimum(r, truth);
}

// Seed 82: the joint stage ends 0.4 % / 1.5 % from the truth's friction (static 32.381 N,
// Stribeck 0.01320 m/s) in a near minimum of its own: cost 47889 against 33584 in the main one,
// the encoder's residual correlation time 8.27. The restart's moves of x1.04, x0.8 and back
// jump over the main minimum to costs of 113623 and 72696 (measured before the small moves);
// a small move along the valley goes home.
TEST(IdentifyAccuracy, FrictionRestartFindsTheMainMinimumNextToANearOne) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(82, truth);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  expect_main_friction_minimum(r, truth);
  EXPECT_LT(r.summary.residual_correlation_samples, 1.5) << r.summary.FullReport();
  for (const auto& e : r.estimates) {
    if (e.id == ParamId::static_n) {
      EXPECT_NEAR(e.estimate, truth[e.id], 0.002 * truth[e.id]);
    }
  }
}

// Seed 142: the joint stage ends at cost 60,424 with coloured residuals; the restart's first
// large move (x1.04, x0.8) ends white at 33,167, beside the main minimum (33,132): static_n
// 32.636 N, 17.5 reported errors from the truth, which the white residuals let stand. The small
// moves from that point reach the main one (measured: 32.4972 N, 0.0129953 m/s).
TEST(IdentifyAccuracy, FrictionRestartRefinesAWhiteLargeMoveIntoTheMainMinimum) {
  const plant::Params truth = far_truth();
  const IdentifyResult r = study_fit(142, truth);
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  expect_main_friction_minimum(r, truth);
  for (const auto& e : r.estimates) {
    if (e.id == ParamId::static_n || e.id == ParamId::stribeck_mps) {
      EXPECT_LT(std::abs(e.estimate - truth[e.id]), 3.0 * e.std_error) << e.name << " " << e.estimate;
    }
  }
}

}  // namespace
}  // namespace pneuforce::identify
