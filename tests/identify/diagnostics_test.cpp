// Does the model explain the data (issue 14): the free-run residual diagnostics stay quiet on
// the spec rig and flag a rig with LuGre friction: the same chirp design and seeds, a
// mechanics-only fit (the friction's stage), 6 s estimation and 4 s validation logs.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "../../identify/src/internal.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {
namespace {

db::RigLog experiment(double duration_s, std::uint64_t seed, plant::Mismatch mismatch) {
  ExperimentOptions o;
  o.design = "chirp";
  o.duration_s = duration_s;
  o.seed = seed;
  o.mismatch = mismatch;
  ExperimentResult r = run_experiment(o);
  EXPECT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.log.meta("mismatch").value_or("none"), plant::to_string(mismatch));
  r.log.set_meta("source", "chirp-" + std::to_string(seed));
  return r.log;
}

IdentifySummary identify_on(plant::Mismatch mismatch) {
  IdentifyOptions o;
  o.stages = {Stage::mechanics};
  for (auto id : {plant::ParamId::polytropic_n, plant::ParamId::c_fill1, plant::ParamId::c_exh1,
                  plant::ParamId::c_fill2, plant::ParamId::c_exh2, plant::ParamId::critical_ratio})
    o.parameters[static_cast<int>(id)].free = false;
  const IdentifyResult r = identify({experiment(6.0, 21, mismatch)}, {experiment(4.0, 22, mismatch)}, o);
  EXPECT_TRUE(r.summary.ok) << r.summary.message;
  const std::string full = r.summary.FullReport();
  const auto at = full.find("Does the model");
  if (at != std::string::npos)
    std::cout << plant::to_string(mismatch) << ":\n" << full.substr(at, full.find("\n\n", at) - at) << "\n";
  return r.summary;
}

const ResidualDiagnostic* find(const IdentifySummary& s, const std::string& log, const std::string& channel) {
  for (const auto& d : s.diagnostics)
    if (d.log == log && d.channel == channel) return &d;
  return nullptr;
}

TEST(IdentifyDiagnostics, QuietOnTheSpecRigAndFlagsLuGreFriction) {
  const IdentifySummary spec = identify_on(plant::Mismatch::none);
  const IdentifySummary lugre = identify_on(plant::Mismatch::lugre);
  for (const IdentifySummary* s : {&spec, &lugre}) {
    ASSERT_EQ(s->diagnostics.size(), 4u);  // f and x of both logs (the mechanics free run)
    for (const auto& d : s->diagnostics) {
      EXPECT_EQ(d.lags, 25);
      EXPECT_NEAR(d.lag_s, 0.02, 1e-12);
      EXPECT_NEAR(d.band, 2.576 / std::sqrt(d.count), 1e-3);
    }
  }
  // The spec rig: the force residual is white and the summary says nothing.
  EXPECT_TRUE(spec.model_explains_data()) << spec.explains;
  EXPECT_EQ(spec.BriefReport().find("does not explain"), std::string::npos);
  EXPECT_FALSE(spec.above_noise) << spec.above_noise_line;
  for (const char* log : {"chirp-21", "chirp-22"}) {
    const ResidualDiagnostic* f = find(spec, log, "f");
    ASSERT_NE(f, nullptr) << log;
    EXPECT_TRUE(f->white) << log << " Q " << f->ljung_box_q;
    EXPECT_LT(f->ljung_box_q, f->ljung_box_limit) << log;
    // The 12-bit encoder's step (24 um) exceeds its 5 um noise: x is reported, not judged.
    const ResidualDiagnostic* x = find(spec, log, "x");
    ASSERT_NE(x, nullptr) << log;
    EXPECT_TRUE(x->quantization_limited);
    EXPECT_NEAR(x->quantization_step, 0.1 / 4096.0, 1e-9);
  }
  // LuGre: the force residual is coloured on both logs, far beyond the limit, and the one line
  // names the channel and the lag.
  EXPECT_FALSE(lugre.model_explains_data());
  for (const char* log : {"chirp-21", "chirp-22"}) {
    const ResidualDiagnostic* f = find(lugre, log, "f");
    ASSERT_NE(f, nullptr) << log;
    EXPECT_FALSE(f->white) << log;
    EXPECT_GT(f->ljung_box_q, 2.0 * f->ljung_box_limit) << log;
    EXPECT_GT(std::abs(f->worst_autocorrelation), f->band) << log;
  }
  EXPECT_NE(lugre.explains.find("the model does not explain f on chirp-2"), std::string::npos) << lugre.explains;
  EXPECT_NE(lugre.explains.find("at lag "), std::string::npos) << lugre.explains;
  EXPECT_NE(lugre.explains.find("beyond the 99 % band"), std::string::npos) << lugre.explains;
  EXPECT_NE(lugre.BriefReport().find(lugre.explains), std::string::npos);
}

TEST(IdentifyDiagnostics, OptionsOutOfRangeAreRefused) {
  IdentifyOptions o;
  std::string why;
  o.diagnostic_lags = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("diagnostic_lags"), std::string::npos);
  o = IdentifyOptions{};
  o.diagnostic_decimation_s = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("diagnostic_decimation_s"), std::string::npos);
}

// The fit's level against its noise, from the joint stage's residual statistics: seed 82 of the
// three-stage study before the friction restart's small moves (encoder variance 1.92 noise
// variances, correlation time 8.27) is flagged by its correlation although its variance is
// within the limit; a fit in the main minimum (seed 81: 0.65, 1.11) is not; a stage without a
// joint stage (the slide's mechanics x: 317, 91) is not judged.
IdentifySummary judged(const std::vector<ResidualStats>& residuals) {
  IdentifySummary s;
  s.ok = true;
  s.residuals = residuals;
  detail::judge_noise_level(&s);
  return s;
}

ResidualStats stats(const std::string& channel, double variance_factor, double correlation_samples) {
  ResidualStats r;
  r.channel = channel;
  r.variance_factor = variance_factor;
  r.correlation_samples = correlation_samples;
  r.count = 18000;
  return r;
}

TEST(IdentifyDiagnostics, ColouredJointResidualsAreAboveTheNoiseWhateverTheirVariance) {
  const IdentifySummary near = judged({stats("joint f", 1.17, 1.11), stats("joint p1", 1.19, 1.8),
                                       stats("joint x", 1.92, 8.27), stats("continuity", 1.33, 8.27)});
  EXPECT_TRUE(near.above_noise);
  EXPECT_NE(near.above_noise_line.find("joint x residuals correlated over 8.3 samples (limit 3.0"), std::string::npos)
      << near.above_noise_line;
  EXPECT_NE(near.BriefReport().find("CONVERGED ABOVE ITS NOISE"), std::string::npos);

  const IdentifySummary main = judged({stats("joint f", 1.12, 1.0), stats("joint x", 0.65, 1.11)});
  EXPECT_FALSE(main.above_noise) << main.above_noise_line;

  const IdentifySummary slide = judged({stats("mechanics x", 317.0, 91.0), stats("continuity", 1.0, 40.0)});
  EXPECT_FALSE(slide.above_noise);
  EXPECT_TRUE(slide.worst_variance_channel.empty());

  // Both: the variance names the channel first.
  const IdentifySummary both = judged({stats("joint x", 2.77, 12.0)});
  EXPECT_NE(both.above_noise_line.find("joint x residual variance 2.77"), std::string::npos) << both.above_noise_line;
}

}  // namespace
}  // namespace pneuforce::identify
