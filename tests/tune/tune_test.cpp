// The search: a short tuning improves on its start, the stop flag keeps the best so far, the
// options validate themselves, the reports say what happened.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/tune.hpp"
#include "tune_test_support.hpp"

namespace pneuforce::tune {
namespace {

// A deliberately poor PI (gains a decade too small) on the short scenarios.
TuneOptions short_pi_tuning(long long budget) {
  TuneOptions o;
  o.start = controller::builtin_controller_config("pi");
  o.start.pi.kp *= 0.1;
  o.start.pi.ki *= 0.1;
  o.objective = testing::short_objective();
  o.budget = budget;
  return o;
}

TEST(Tune, ShortTuningImprovesOnItsStart) {
  const TuneResult r = tune(plant::simulated_rig_params(), short_pi_tuning(40));
  const TuneSummary& s = r.summary;
  EXPECT_TRUE(s.ok);
  EXPECT_EQ(s.evaluations, 40);
  EXPECT_EQ(s.termination, "budget");
  EXPECT_LT(s.best_cost, 0.8 * s.start_cost) << s.FullReport();
  // The history is the record of the search: best is the running minimum of the costs.
  ASSERT_EQ(r.cost_history.size(), 40u);
  double running = r.cost_history[0];
  for (std::size_t i = 0; i < r.cost_history.size(); ++i) {
    running = std::min(running, r.cost_history[i]);
    EXPECT_EQ(r.best_history[i], running);
  }
  EXPECT_EQ(r.best_evaluation.cost, r.best_history.back());  // re-evaluation is deterministic
  std::string why;
  EXPECT_TRUE(r.best.IsValid(&why)) << why;
  EXPECT_EQ(s.parameters.size(), 2u);
  EXPECT_EQ(s.tuned_episodes.size(), 3u);
  EXPECT_NE(s.FullReport().find("kp"), std::string::npos);
  EXPECT_NE(s.BriefReport().find("40 evaluations"), std::string::npos);
}

TEST(Tune, SameSeedSameResult) {
  auto o = short_pi_tuning(25);
  o.global_algorithm = "GN_ISRES";  // stochastic: the seed must pin it down
  const TuneResult a = tune(plant::simulated_rig_params(), o);
  const TuneResult b = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(a.cost_history, b.cost_history);
  EXPECT_EQ(a.best_vector, b.best_vector);
}

TEST(Tune, StopFlagEndsTheSearchAndKeepsTheBest) {
  std::atomic<bool> stop{false};
  auto o = short_pi_tuning(500);
  o.stop = &stop;
  long long seen = 0;
  o.progress = [&](const TuneProgress& p) {
    seen = p.evaluations;
    if (p.evaluations == 12) stop = true;  // what the SIGINT handler does
  };
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(r.summary.termination, "interrupted");
  EXPECT_EQ(r.summary.evaluations, 12);
  EXPECT_EQ(seen, 12);
  const double best = *std::min_element(r.cost_history.begin(), r.cost_history.end());
  EXPECT_EQ(r.summary.best_cost, best);
  EXPECT_LE(r.summary.best_cost, r.summary.start_cost);
  EXPECT_NE(r.summary.FullReport().find("interrupted"), std::string::npos);
}

TEST(Tune, EveryAlgorithmPairRunsWithinItsBudget) {
  for (const char* g : {"GN_CRS2_LM", "GN_ISRES", "GN_DIRECT_L", "G_MLSL_LDS", "none"})
    for (const char* l : {"LN_BOBYQA", "LN_SBPLX", "LN_NELDERMEAD"}) {
      auto o = short_pi_tuning(12);
      o.objective.scenarios.resize(1);
      o.objective.scenarios[0].duration_s = 0.3;
      o.global_algorithm = g;
      o.local_algorithm = l;
      const TuneResult r = tune(plant::simulated_rig_params(), o);
      EXPECT_LE(r.summary.evaluations, 12) << g << " + " << l;
      EXPECT_GE(r.summary.evaluations, 2) << g << " + " << l;
      EXPECT_LE(r.summary.best_cost, r.summary.start_cost) << g << " + " << l;
    }
}

TEST(Tune, WithoutImprovementTheStartIsReturnedExactly) {
  TuneOptions o;  // the paper-default SMFC: a switching controller that sees round-off
  o.objective = testing::short_objective();
  o.budget = 1;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(r.best, r.start);
  EXPECT_EQ(r.summary.best_cost, r.summary.start_cost);
  EXPECT_EQ(r.cost_history.front(), r.summary.start_cost);
}

TEST(Tune, ConvergedLocalSearchIsRestartedFromItsResult) {
  auto o = short_pi_tuning(300);
  o.objective.scenarios.resize(1);
  o.global_algorithm = "none";
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const auto& st = r.summary.stages;
  ASSERT_GE(st.size(), 3u) << r.summary.FullReport();
  EXPECT_EQ(st[1].stage, "local");
  EXPECT_EQ(st[2].stage, "local-1");
  EXPECT_LE(r.summary.evaluations, 300);
  // Each restart starts from the best so far, so the best never gets worse across stages.
  for (std::size_t i = 2; i < st.size(); ++i) EXPECT_LE(st[i].best_cost, st[i - 1].best_cost);
}

TEST(Tune, RobustTuningUsesTheVariants) {
  auto o = short_pi_tuning(6);
  o.robust.variants = 2;
  o.robust.aggregate = Aggregate::worst;
  o.robust.payloads_kg = {0.0, 1.5};
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(r.variants.size(), 3u);
  EXPECT_EQ(r.summary.variants, 3);
  EXPECT_EQ(r.summary.aggregate, "worst");
  ASSERT_EQ(r.best_evaluation.variant_costs.size(), 3u);
  EXPECT_EQ(r.best_evaluation.cost, *std::max_element(r.best_evaluation.variant_costs.begin(), r.best_evaluation.variant_costs.end()));
}

TEST(Tune, OptionsValidateThemselves) {
  TuneOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.global_algorithm = "GN_MAGIC";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("global_algorithm"), std::string::npos);
  o = TuneOptions{};
  o.budget = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(tune(plant::simulated_rig_params(), o), InputError);
  o = TuneOptions{};
  o.objective.air_weight = -1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("objective.air_weight"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::tune
