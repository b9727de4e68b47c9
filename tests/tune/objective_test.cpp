// The objective's mechanics: normalisation, determinism whatever the threads, the penalty path.
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/objective.hpp"
#include "tune_test_support.hpp"

namespace pneuforce::tune {
namespace {

using controller::builtin_controller_config;

TEST(Objective, ReferenceControllerCostsTheSumOfTheWeights) {
  ObjectiveOptions o = testing::short_objective();
  o.error_weight = 1.0;
  o.chattering_weight = 0.2;
  o.air_weight = 0.3;
  Objective objective(testing::nominal_plant(), o);
  ASSERT_EQ(objective.reference_scores().size(), o.scenarios.size());
  for (const auto& e : objective.reference_scores()) {
    EXPECT_TRUE(e.ok) << e.scenario << ": " << e.failure;
    EXPECT_NEAR(e.cost, 1.5, 1e-12) << e.scenario;
  }
  EXPECT_NEAR(objective.cost(o.reference), 1.5, 1e-12);
  // Another controller scores differently: the objective sees the difference.
  EXPECT_GT(std::abs(objective.cost(builtin_controller_config("smfc")) - 1.5), 1e-6);
}

TEST(Objective, RangeNormalisationAndErrorMetrics) {
  ObjectiveOptions o = testing::short_objective();
  o.normalisation = Normalisation::range_duration;
  o.chattering_weight = o.air_weight = 0.0;
  Objective iae(testing::nominal_plant(), o);
  EXPECT_TRUE(iae.reference_scores().empty());
  const Evaluation ev = iae.evaluate(builtin_controller_config("pi"));
  // IAE over (range x duration): the mean absolute error as a fraction of the range.
  const auto& s0 = o.scenarios[0];
  EXPECT_NEAR(ev.episodes[0].cost, ev.episodes[0].metrics.iae_ns / (200.0 * s0.duration_s), 0.02 * ev.episodes[0].cost);
  o.error_metric = ErrorMetric::ise;
  Objective ise(testing::nominal_plant(), o);
  EXPECT_NE(ise.cost(builtin_controller_config("pi")), ev.cost);
}

TEST(Objective, DeterministicForASeedWhateverTheThreads) {
  ObjectiveOptions o = testing::short_objective();
  o.rig = RigMode::noisy;
  o.seed = 42;
  o.threads = 1;
  Objective one(testing::nominal_plant(), o);
  o.threads = 3;  // more threads than cores: the scheduling differs, the result must not
  Objective three(testing::nominal_plant(), o);
  const auto c = builtin_controller_config("smfc");
  const double a = one.cost(c);
  EXPECT_EQ(a, three.cost(c));
  EXPECT_EQ(a, three.cost(c));  // and again: no state leaks from one evaluation to the next
  EXPECT_EQ(a, one.cost(c));
  o.seed = 43;
  Objective other(testing::nominal_plant(), o);
  EXPECT_NE(a, other.cost(c));  // the noise really is seeded
}

TEST(Objective, NoiseDrawsScoreTheMeanOfTheirRealisations) {
  ObjectiveOptions o = testing::short_objective();
  o.rig = RigMode::noisy;
  o.seed = 42;
  o.threads = 2;
  const auto c = builtin_controller_config("smfc");
  // Draw d is the single-draw objective at seed + 1000 d.
  std::vector<Evaluation> single;
  for (std::uint64_t d = 0; d < 3; ++d) {
    ObjectiveOptions one = o;
    one.seed = o.seed + 1000 * d;
    Objective objective(testing::nominal_plant(), one);
    single.push_back(objective.evaluate(c));
  }
  o.noise_draws = 3;
  Objective three(testing::nominal_plant(), o);
  const Evaluation ev = three.evaluate(c);
  ASSERT_EQ(ev.episodes.size(), single[0].episodes.size());
  for (std::size_t i = 0; i < ev.episodes.size(); ++i) {
    double iae = 0.0, tv = 0.0, worst = 0.0;
    for (const auto& s : single) {
      iae += s.episodes[i].metrics.iae_ns / 3.0;
      tv += s.episodes[i].metrics.tv_per_s / 3.0;
      worst = std::max(worst, s.episodes[i].metrics.max_abs_n);
    }
    EXPECT_NEAR(ev.episodes[i].metrics.iae_ns, iae, 1e-12 * iae) << ev.episodes[i].scenario;
    EXPECT_NEAR(ev.episodes[i].metrics.tv_per_s, tv, 1e-12 * tv) << ev.episodes[i].scenario;
    EXPECT_EQ(ev.episodes[i].metrics.max_abs_n, worst) << ev.episodes[i].scenario;
    EXPECT_NE(ev.episodes[i].metrics.iae_ns, single[0].episodes[i].metrics.iae_ns);  // the draws differ
  }
  o.threads = 1;
  Objective serial(testing::nominal_plant(), o);
  EXPECT_EQ(serial.cost(c), ev.cost);  // deterministic whatever the threads
  // Without noise every draw would be the same episode: refused.
  o.rig = RigMode::model;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("noise_draws"), std::string::npos);
}

TEST(Objective, UnstableControllerGetsALargeFiniteCost) {
  ObjectiveOptions o = testing::short_objective();
  o.scenarios = {*sim::find_scenario("sine-high-p3")};
  o.scenarios[0].duration_s = 1.0;
  Objective objective(testing::nominal_plant(), o);
  auto hot = builtin_controller_config("pi");
  hot.pi.kp = 0.1;  // far too much gain: bang-bang oscillation that slams the piston back
  hot.pi.ki = 5.0;
  const Evaluation ev = objective.evaluate(hot);
  ASSERT_EQ(ev.failures, 1);
  EXPECT_FALSE(ev.episodes[0].ok);
  EXPECT_FALSE(ev.episodes[0].failure.empty());
  EXPECT_TRUE(std::isfinite(ev.cost));
  EXPECT_GE(ev.cost, o.failure_cost);
  EXPECT_LE(ev.cost, 2.0 * o.failure_cost);
}

TEST(Objective, RigLimitAndInvalidControllerArePenalisedNotThrown) {
  ObjectiveOptions o = testing::short_objective();
  o.max_error_n = 1.0;  // every real controller breaks a 1 N limit
  Objective strict(testing::nominal_plant(), o);
  const Evaluation ev = strict.evaluate(builtin_controller_config("smfc"));
  EXPECT_EQ(ev.failures, static_cast<int>(o.scenarios.size()));
  EXPECT_NE(ev.episodes[0].failure.find("max_error_n"), std::string::npos);
  EXPECT_NEAR(ev.cost, o.failure_cost, 1e-9);  // ran to the end: the smallest penalty

  Objective objective(testing::nominal_plant(), testing::short_objective());
  auto broken = builtin_controller_config("smfc");
  broken.smfc.c1.in_b1 = 0.9;  // breakpoints out of order
  const Evaluation bad = objective.evaluate(broken);
  EXPECT_EQ(bad.failures, static_cast<int>(o.scenarios.size()));
  EXPECT_DOUBLE_EQ(bad.cost, 2.0 * o.failure_cost);
}

TEST(Objective, AggregatesOverVariants) {
  ObjectiveOptions o = testing::short_objective();
  auto variants = testing::nominal_plant();
  variants.push_back(PlantVariant{"heavy", variants[0].params, 3.0});
  variants.push_back(PlantVariant{"stiff", variants[0].params, 0.0});
  variants[2].params[plant::ParamId::stiffness_npm] *= 2.0;
  const auto c = builtin_controller_config("smc");
  o.aggregate = Aggregate::mean;
  const Evaluation mean = Objective(variants, o).evaluate(c);
  ASSERT_EQ(mean.variant_costs.size(), 3u);
  o.aggregate = Aggregate::mean_plus_k_std;
  o.k_std = 2.0;
  const double mk = Objective(variants, o).cost(c);
  o.aggregate = Aggregate::worst;
  const double worst = Objective(variants, o).cost(c);
  double m = 0.0, v = 0.0, w = 0.0;
  for (double x : mean.variant_costs) m += x / 3.0, w = std::max(w, x);
  for (double x : mean.variant_costs) v += (x - m) * (x - m) / 3.0;
  EXPECT_NEAR(mean.cost, m, 1e-12);
  EXPECT_NEAR(mk, m + 2.0 * std::sqrt(v), 1e-12);
  EXPECT_NEAR(worst, w, 1e-12);
}

TEST(Objective, OptionsValidateThemselves) {
  ObjectiveOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.chattering_weight = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("chattering_weight"), std::string::npos);
  o = ObjectiveOptions{};
  o.scenarios.clear();
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(Objective(testing::nominal_plant(), o), InputError);
}

}  // namespace
}  // namespace pneuforce::tune

namespace pneuforce::tune {
namespace {

TEST(Objective, ModelModeKeepsTheValveAndIsNoiseFree) {
  ObjectiveOptions o = testing::short_objective();
  const auto c = controller::builtin_controller_config("smfc");
  o.rig = RigMode::model;
  o.seed = 1;
  const double model = Objective(testing::nominal_plant(), o).cost(c);
  o.seed = 2;
  EXPECT_EQ(Objective(testing::nominal_plant(), o).cost(c), model);  // no noise: the seed is irrelevant
  o.rig = RigMode::ideal;
  const double ideal = Objective(testing::nominal_plant(), o).cost(c);
  EXPECT_NE(ideal, model);  // the simulated rig's plant has a valve deadband and lag; ideal drops them
  // Without valve dynamics in the parameters, model and ideal are the same plant.
  std::vector<PlantVariant> no_valve{{"reference", plant::reference_params(), 0.0}};
  o.rig = RigMode::model;
  const double a = Objective(no_valve, o).cost(c);
  o.rig = RigMode::ideal;
  EXPECT_NEAR(Objective(no_valve, o).cost(c), a, 1e-9 * a);
}

}  // namespace
}  // namespace pneuforce::tune
