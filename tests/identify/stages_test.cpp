// Any subset of stages is a run of its own (issue 14): a mechanics-only identification of a
// slide that is not a pneumatic cylinder, the refusals of subsets and logs that cannot work.
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {
namespace {

using plant::ParamId;

// The configuration a user would write for the slide: its geometry, everything fixed but the
// mass and the viscous and Coulomb friction, which start 30 % off.
IdentifyOptions slide_options(const plant::Params& truth) {
  IdentifyOptions o;
  for (auto& c : o.parameters) c.free = false;
  for (const auto& row : plant::param_table()) o.parameters[static_cast<int>(row.id)].start = truth[row.id];
  o.parameters[static_cast<int>(ParamId::contact_m)].upper = truth[ParamId::stroke_m];
  auto free = [&](ParamId id, double start) {
    auto& c = o.parameters[static_cast<int>(id)];
    c.free = true;
    c.start = start;
  };
  free(ParamId::mass_kg, 0.7 * truth[ParamId::mass_kg]);
  free(ParamId::viscous_nspm, 1.3 * truth[ParamId::viscous_nspm]);
  free(ParamId::coulomb_n, 0.7 * truth[ParamId::coulomb_n]);
  o.stages = {Stage::mechanics};
  return o;
}

TEST(IdentifyStages, MechanicsOnlyOnASlideSucceedsWithIntervalsThatCoverTheTruth) {
  SlideOptions so;
  so.seed = 3;
  const db::RigLog log = simulated_slide_log(so);
  const IdentifyResult r = identify({log}, {}, slide_options(so.truth));
  ASSERT_TRUE(r.summary.ok) << r.summary.FullReport();
  std::cout << r.summary.FullReport() << "\n";
  int free = 0;
  for (const auto& e : r.estimates) {
    if (e.fixed) continue;
    ++free;
    const double t = so.truth[e.id];
    EXPECT_GE(t, e.ci_low) << e.name;
    EXPECT_LE(t, e.ci_high) << e.name;
    EXPECT_NEAR(e.estimate, t, 0.03 * t) << e.name;
    // Intervals of a plausible width: not 700 times too wide (the issue), not vanishing.
    EXPECT_LT(e.std_error, 0.02 * t) << e.name;
    EXPECT_GT(e.std_error, 1e-5 * t) << e.name;
  }
  EXPECT_EQ(free, 3);
  // Its x residual is mostly the measured pressures' noise integrated (hundreds of encoder noise
  // variances on a good fit): the level against the noise is judged on joint fits only.
  EXPECT_FALSE(r.summary.above_noise) << r.summary.above_noise_line;
  EXPECT_TRUE(r.summary.worst_variance_channel.empty());
  ASSERT_EQ(r.summary.fits.size(), 1u);
  const LogFit& fit = r.summary.fits.front();
  EXPECT_EQ(fit.simulation, Simulation::mechanics);
  ASSERT_EQ(fit.channels.size(), 2u);  // f and x
  EXPECT_TRUE(std::isnan(fit.channels[0].fit_percent)) << "the force channel does not move: no fit %";
  EXPECT_GT(fit.channels[1].fit_percent, 80.0) << "x simulated from the measured pressures";
  ASSERT_EQ(fit.traces.size(), 2u);
  EXPECT_EQ(fit.traces[1].channel, "x");
  EXPECT_EQ(fit.traces[1].simulated.size(), log.rows());
  EXPECT_EQ(fit.t.size(), log.rows());
  EXPECT_NE(r.summary.fit_meaning.find("mechanics"), std::string::npos);
  // Without a joint stage the mechanics runs its equation error, then its output error.
  ASSERT_EQ(r.summary.stages.size(), 2u);
  for (const auto& st : r.summary.stages) {
    EXPECT_EQ(st.stage, Stage::mechanics);
    EXPECT_EQ(st.termination_type, Termination::converged) << st.termination;
  }
  EXPECT_EQ(r.summary.stages[0].method, "equation error");
  EXPECT_EQ(r.summary.stages[1].method, "output error");
}

std::string input_error(const std::vector<db::RigLog>& logs, const IdentifyOptions& o) {
  try {
    identify(logs, {}, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(IdentifyStages, ConstantCommandsAreRefusedOnlyForStagesThatUseThem) {
  SlideOptions so;
  so.duration_s = 3.0;
  const db::RigLog log = simulated_slide_log(so);
  IdentifyOptions o = slide_options(so.truth);
  o.stages = {Stage::mechanics, Stage::joint};
  const std::string e = input_error({log}, o);
  EXPECT_NE(e.find("joint stage"), std::string::npos) << e;
  EXPECT_NE(e.find("valve commands are constant"), std::string::npos) << e;
}

TEST(IdentifyStages, ASubsetThatCannotDetermineAFreeParameterNamesIt) {
  SlideOptions so;
  so.duration_s = 3.0;
  const db::RigLog log = simulated_slide_log(so);
  IdentifyOptions o = slide_options(so.truth);
  o.parameters[static_cast<int>(ParamId::c_fill1)].free = true;
  o.parameters[static_cast<int>(ParamId::polytropic_n)].free = true;
  const std::string e = input_error({log}, o);
  EXPECT_NE(e.find("c_fill1"), std::string::npos) << e;
  EXPECT_NE(e.find("polytropic_n"), std::string::npos) << e;
  EXPECT_EQ(e.find("mass_kg"), std::string::npos) << e;
}

TEST(IdentifyStages, AStageWhoseChannelsDoNotMoveIsRefused) {
  SlideOptions so;
  so.duration_s = 3.0;
  db::RigLog log = simulated_slide_log(so);
  for (double& v : log.data[*log.column_index("x")]) v = 0.2;
  const std::string e = input_error({log}, slide_options(so.truth));
  EXPECT_NE(e.find("too little excitation for the mechanics stage"), std::string::npos) << e;
}

TEST(IdentifyStages, NonFiniteValuesAreRefusedWithTheirRow) {
  SlideOptions so;
  so.duration_s = 3.0;
  db::RigLog log = simulated_slide_log(so);
  log.set_meta("source", "slide.csv");
  log.data[*log.column_index("p1")][41] = NAN;
  const std::string e = input_error({log}, slide_options(so.truth));
  EXPECT_NE(e.find("slide.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("'p1'"), std::string::npos) << e;
  EXPECT_NE(e.find("row 42"), std::string::npos) << e;
}

}  // namespace
}  // namespace pneuforce::identify
