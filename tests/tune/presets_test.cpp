// Presets, warm-start embeddings and the new coordinates: the equivalent control's six, the
// fixed-gain ablation (gain_min = gain_max at every box point), the model-based SMC (alpha = 0
// stays 0), and the groups the staged search moves.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "pneuforce/tune/objective.hpp"
#include "pneuforce/tune/parameterisation.hpp"
#include "pneuforce/tune/presets.hpp"
#include "tune_test_support.hpp"

namespace pneuforce::tune {
namespace {

std::vector<double> random_point(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t(static_cast<std::size_t>(n));
  for (double& v : t) v = u(rng);
  return t;
}

TEST(Presets, EquivalentControlAddsItsSixCoordinatesOnThePlantTunedOn) {
  plant::Params lab = plant::simulated_rig_params();
  lab[plant::ParamId::coulomb_n] *= 1.5;
  for (Preset p : {Preset::pi, Preset::smc, Preset::smfc}) {
    const TunePreset off = make_preset(p, lab, false), on = make_preset(p, lab, true);
    const Parameterisation a(off.start, off.parameters), b(on.start, on.parameters);
    EXPECT_EQ(b.dimension(), a.dimension() + 6) << to_string(p);
    // The four of the feedforward with the core gains, the active damping's two a stage later.
    const auto& coords = b.coordinates();
    const std::size_t n = coords.size();
    EXPECT_EQ(coords[n - 3].name, "equivalent.deadband_share");
    EXPECT_EQ(coords[n - 3].group, CoordinateGroup::core);
    EXPECT_EQ(coords[n - 2].name, "equivalent.damping_per_s");
    EXPECT_EQ(coords[n - 1].name, "equivalent.damping_washout_hz");
    EXPECT_EQ(coords[n - 1].group, CoordinateGroup::scales);
    // Switched off, the damping keeps the start's (off) and the box has the four.
    TunePreset without = on;
    without.parameters.damping = false;
    EXPECT_EQ(Parameterisation(without.start, without.parameters).dimension(), a.dimension() + 4);
    std::mt19937 rng(3);
    for (int k = 0; k < 50; ++k) {
      const auto c = b.to_config(random_point(b.dimension(), rng));
      std::string why;
      ASSERT_TRUE(c.IsValid(&why)) << why;
      const auto& eq = p == Preset::pi ? c.pi.equivalent : p == Preset::smc ? c.smc.equivalent : c.smfc.equivalent;
      EXPECT_TRUE(eq.enabled);
      EXPECT_EQ(eq.plant.values, lab.values);  // the embedded plant is the one tuned on
    }
    EXPECT_NE(controller_terms(on.start).find("equivalent control"), std::string::npos);
    EXPECT_NE(controller_terms(off.start).find("feedback only"), std::string::npos);
  }
}

TEST(Presets, ModelBasedSmcIsPureSwitchingPlusEquivalentControl) {
  const TunePreset mb = make_preset(Preset::model_based_smc, plant::simulated_rig_params(), false);
  const Parameterisation p(mb.start, mb.parameters);
  std::vector<std::string> names;
  for (const auto& c : p.coordinates()) names.push_back(c.name);
  EXPECT_EQ(names, (std::vector<std::string>{"c1", "lambda", "eps", "equivalent.gain", "equivalent.preview_s",
                                             "equivalent.friction_share", "equivalent.deadband_share",
                                             "equivalent.damping_per_s", "equivalent.damping_washout_hz"}));
  std::mt19937 rng(5);
  for (int k = 0; k < 20; ++k) {
    const auto c = p.to_config(random_point(p.dimension(), rng));
    EXPECT_EQ(c.smc.alpha1, 0.0);
    EXPECT_EQ(c.smc.alpha2, 0.0);
    EXPECT_TRUE(c.smc.equivalent.enabled);
  }
  EXPECT_NE(controller_terms(mb.start).find("pure switching"), std::string::npos);
}

TEST(Presets, FixedGainAblationKeepsGainMinEqualToGainMax) {
  const TunePreset fx = make_preset(Preset::smfc_fixed_gains, plant::simulated_rig_params(), true);
  const Parameterisation p(fx.start, fx.parameters);
  EXPECT_EQ(p.dimension(), 4 + 1 + 6);  // c1, alpha1, alpha2, lambda; eps; equivalent with damping
  std::mt19937 rng(7);
  for (int k = 0; k < 50; ++k) {
    const auto t = random_point(p.dimension(), rng);
    const auto c = p.to_config(t);
    for (const auto* f : {&c.smfc.c1, &c.smfc.valve[0].alpha1, &c.smfc.valve[0].alpha2, &c.smfc.valve[0].lambda,
                          &c.smfc.valve[1].lambda})
      EXPECT_EQ(f->gain_min, f->gain_max);
    const auto back = p.to_vector(c);
    for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(back[i], t[i], 1e-9);
  }
  EXPECT_NE(controller_terms(p.start()).find("fixed gains"), std::string::npos);
}

TEST(Presets, SmfcCoordinatesComeInThreeGroups) {
  const TunePreset s = make_preset(Preset::smfc, plant::simulated_rig_params(), true);
  const Parameterisation p(s.start, s.parameters);
  int counts[3] = {0, 0, 0};
  for (const auto& c : p.coordinates()) {
    ++counts[static_cast<int>(c.group)];
    if (c.name.ends_with("gain_max") || c.name == "eps") {
      EXPECT_EQ(c.group, CoordinateGroup::core) << c.name;
    }
    if (c.name.find("_b") != std::string::npos) {
      EXPECT_EQ(c.group, CoordinateGroup::breakpoints) << c.name;
    }
  }
  EXPECT_EQ(counts[0], 4 + 1 + 4);  // gain_max x 4, eps, equivalent x 4
  EXPECT_EQ(counts[1], 4 + 4 + 2);  // input_scale x 4, gain_min x 4, the active damping's two
  EXPECT_EQ(counts[2], 16);         // 4 breakpoints x 4 systems
}

TEST(Presets, EmbeddedSmcBehavesExactlyAsTheSmc) {
  auto smc = controller::builtin_controller_config("smc");
  smc.smc.c1 = 12.0;
  smc.smc.alpha1 = 0.03;
  smc.smc.alpha2 = 0.0008;
  smc.smc.lambda = 0.2;
  smc.smc.eps = 30.0;
  const auto smfc = embed_controller(smc, controller::builtin_controller_config("smfc"));
  ASSERT_TRUE(smfc.has_value());
  EXPECT_EQ(smfc->kind, controller::ControllerKind::smfc);
  Objective objective(testing::nominal_plant(), testing::short_objective());
  const Evaluation a = objective.evaluate(smc), b = objective.evaluate(*smfc);
  for (std::size_t i = 0; i < a.episodes.size(); ++i)
    EXPECT_NEAR(a.episodes[i].metrics.iae_ns, b.episodes[i].metrics.iae_ns, 1e-9 * a.episodes[i].metrics.iae_ns);
  const auto pi = controller::builtin_controller_config("pi");
  EXPECT_FALSE(embed_controller(*smfc, pi).has_value());  // an SMFC into a PI does not exist
  EXPECT_EQ(parse_preset("model-based-smc"), Preset::model_based_smc);
}

// Into an SMFC with a rate schedule, an SMC (or an SMFC without one) goes in as the constant
// schedule of its eps and damping: the same controller, and the schedule's coordinates replace
// eps and damping_per_s.
TEST(Presets, AnSmcEmbedsInARateScheduledSmfcAsItsConstantSchedule) {
  TunePreset smc = make_preset(Preset::smc, testing::nominal_plant()[0].params, true);
  smc.start.smc.eps = 30.0;
  smc.start.smc.equivalent.damping_per_s = 12.0;
  TunePreset smfc = make_preset(Preset::smfc, testing::nominal_plant()[0].params, true);
  smfc.start.smfc.rate_schedule.enabled = true;
  smfc.start.smfc.rate_schedule.scale_nps = 400.0;
  const auto embedded = embed_controller(smc.start, smfc.start);
  ASSERT_TRUE(embedded.has_value());
  const controller::RateScheduleConfig& r = embedded->smfc.rate_schedule;
  EXPECT_TRUE(r.enabled);
  EXPECT_EQ(r.scale_nps, 400.0);
  EXPECT_EQ(r.eps_at_rest, 30.0);
  EXPECT_EQ(r.eps_in_motion, 30.0);
  EXPECT_EQ(r.damping_at_rest_per_s, 12.0);
  EXPECT_EQ(r.damping_in_motion_per_s, 12.0);
  Objective objective(testing::nominal_plant(), testing::short_objective());
  const Evaluation a = objective.evaluate(smc.start), b = objective.evaluate(*embedded);
  for (std::size_t i = 0; i < a.episodes.size(); ++i)
    EXPECT_NEAR(a.episodes[i].metrics.iae_ns, b.episodes[i].metrics.iae_ns, 1e-9 * a.episodes[i].metrics.iae_ns);
  // An SMFC without a schedule goes in the same way.
  const auto unscheduled =
      embed_controller(smc.start, make_preset(Preset::smfc, testing::nominal_plant()[0].params, true).start);
  ASSERT_TRUE(unscheduled.has_value());
  EXPECT_EQ(embed_controller(*unscheduled, smfc.start)->smfc.rate_schedule, r);

  const Parameterisation p(smfc.start, smfc.parameters);
  std::vector<std::string> names;
  for (const Coordinate& c : p.coordinates()) names.push_back(c.name);
  for (const char* name :
       {"rate_schedule.eps_at_rest", "rate_schedule.eps_in_motion", "rate_schedule.damping_at_rest_per_s",
        "rate_schedule.damping_in_motion_per_s", "rate_schedule.scale_nps", "rate_schedule.filter_s"})
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  for (const char* name : {"eps", "equivalent.damping_per_s"})
    EXPECT_EQ(std::find(names.begin(), names.end(), name), names.end()) << name;
  EXPECT_NE(std::find(names.begin(), names.end(), "equivalent.damping_washout_hz"), names.end());
  std::mt19937 rng(3);
  for (int k = 0; k < 20; ++k) {
    const std::vector<double> t = random_point(p.dimension(), rng);
    const std::vector<double> back = p.to_vector(p.to_config(t));
    for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(back[i], t[i], 1e-9) << p.coordinates()[i].name;
  }
}

// beta = +alpha and lambda = 0 leave no switching: the embedded PI is the PI, with and without
// the equivalent control, so a warm start from a tuned PI starts exactly where the PI ended.
TEST(Presets, EmbeddedPiBehavesExactlyAsThePi) {
  for (bool equivalent : {false, true}) {
    auto pi = controller::builtin_controller_config("pi");
    pi.pi.kp = 0.003;
    pi.pi.ki = 0.07;
    pi.pi.equivalent.enabled = equivalent;
    Objective objective(testing::nominal_plant(), testing::short_objective());
    const Evaluation a = objective.evaluate(pi);
    for (const char* kind : {"smc", "smfc"}) {
      const auto embedded = embed_controller(pi, controller::builtin_controller_config(kind));
      ASSERT_TRUE(embedded.has_value()) << kind;
      const Evaluation b = objective.evaluate(*embedded);
      for (std::size_t i = 0; i < a.episodes.size(); ++i)
        EXPECT_NEAR(a.episodes[i].metrics.iae_ns, b.episodes[i].metrics.iae_ns, 1e-9 * a.episodes[i].metrics.iae_ns)
            << kind << (equivalent ? " with" : " without") << " equivalent control, case " << i;
    }
  }
}

}  // namespace
}  // namespace pneuforce::tune
