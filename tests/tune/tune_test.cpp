// The search: a short tuning improves on its start, the stop flag keeps the best so far, an
// optimiser that throws gives a failed status with its message, warm starts are scored as
// themselves, the held-out set is reported, the options validate themselves.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/presets.hpp"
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
  o.holdout.clear();
  o.budget = budget;
  return o;
}

// A progress stream's count: monotone while every report is one evaluation after the last, of
// one budget.
struct ProgressCount {
  long long last = 0;
  bool monotone = true;
  std::function<void(const TuneProgress&)> callback(long long budget) {
    return [this, budget](const TuneProgress& p) {
      monotone = monotone && p.evaluations == last + 1 && p.budget == budget;
      last = p.evaluations;
    };
  }
};

TEST(Tune, ShortTuningImprovesOnItsStart) {
  const TuneResult r = tune(plant::simulated_rig_params(), short_pi_tuning(40));
  const TuneSummary& s = r.summary;
  EXPECT_TRUE(s.ok);
  EXPECT_LE(s.evaluations, 40);
  // It either used its budget or every local search converged before it.
  EXPECT_EQ(s.status, s.evaluations == 40 ? Termination::budget : Termination::converged) << s.FullReport();
  EXPECT_EQ(s.termination, to_string(s.status));
  // The start is every case's baseline: it scores 1 exactly, and a poor PI is far from it.
  EXPECT_EQ(s.start_cost, 1.0);
  EXPECT_LT(s.best_cost, 0.8 * s.start_cost) << s.FullReport();
  // The history is the record of the search: best is the running minimum of the costs.
  ASSERT_EQ(r.cost_history.size(), static_cast<std::size_t>(s.evaluations));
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
  EXPECT_NE(s.BriefReport().find(std::to_string(s.evaluations) + " evaluations"), std::string::npos);
}

// A progress callback that throws inside NLopt's optimize(): NLopt catches it, stops and
// rethrows its own failure; the run must say "failed" with that message and keep its best.
TEST(Tune, OptimiserThatThrowsIsReportedAsFailedWithItsMessage) {
  auto o = short_pi_tuning(200);
  o.progress = [](const TuneProgress& p) {
    if (p.evaluations == 15) throw std::runtime_error("disk full");
  };
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.status, Termination::failed);
  EXPECT_EQ(s.termination, "failed");
  EXPECT_NE(s.message.find("nlopt failure"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("disk full"), std::string::npos) << s.message;
  ASSERT_FALSE(s.stages.empty());
  EXPECT_EQ(s.stages.back().status, Termination::failed);
  EXPECT_EQ(s.evaluations, 15);  // nothing ran after the failure
  EXPECT_EQ(s.best_cost, *std::min_element(r.cost_history.begin(), r.cost_history.end()));
  EXPECT_NE(s.BriefReport().find("failed"), std::string::npos);
}

TEST(Tune, TerminationNamesRoundTrip) {
  for (Termination t : {Termination::converged, Termination::budget, Termination::time_limit, Termination::interrupted,
                        Termination::failed})
    EXPECT_EQ(parse_termination(to_string(t)), t);
  EXPECT_EQ(parse_termination("time limit"), Termination::time_limit);
  EXPECT_FALSE(parse_termination("done").has_value());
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
  EXPECT_EQ(r.summary.status, Termination::interrupted);
  EXPECT_TRUE(r.summary.ok);
  EXPECT_EQ(r.summary.evaluations, 12);
  EXPECT_EQ(seen, 12);
  const double best = *std::min_element(r.cost_history.begin(), r.cost_history.end());
  EXPECT_EQ(r.summary.best_cost, best);  // the best seen is kept (the start is scored first)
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
      EXPECT_TRUE(r.summary.ok) << g << " + " << l << ": " << r.summary.message;
    }
}

TEST(Tune, WithoutImprovementTheStartIsReturnedExactly) {
  TuneOptions o;  // the hand-set default SMFC: a switching controller that sees round-off
  o.objective = testing::short_objective();
  o.holdout.clear();
  o.budget = 1;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(r.best, r.start);
  EXPECT_EQ(r.summary.best_cost, r.summary.start_cost);
  EXPECT_EQ(r.cost_history.front(), r.summary.start_cost);
}

TEST(Tune, StagesRunInOrderAndTheBestNeverGetsWorse) {
  auto o = short_pi_tuning(300);
  o.objective.scenarios.resize(1);
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const auto& st = r.summary.stages;
  ASSERT_GE(st.size(), 2u) << r.summary.FullReport();
  EXPECT_EQ(st[0].stage, "start-1");
  EXPECT_EQ(st[0].dimension, 2);
  std::size_t polish = 0;
  while (polish < st.size() && st[polish].stage.rfind("polish", 0) != 0) ++polish;
  ASSERT_LT(polish, st.size()) << r.summary.FullReport();
  EXPECT_LE(r.summary.evaluations, 300);
  // Each stage starts from the best so far, so the best never gets worse across stages.
  for (std::size_t i = 1; i < st.size(); ++i) EXPECT_LE(st[i].best_cost, st[i - 1].best_cost);
  // The local searches from different starts are independent: each reports its own best.
  for (const auto& stage : st) EXPECT_GE(stage.stage_cost, r.summary.best_cost);
  if (r.summary.status == Termination::converged) {
    EXPECT_LT(r.summary.evaluations, 300);
  }
}

TEST(Tune, EmbeddedSmcIsScoredExactlyAsAWarmStart) {
  TuneOptions o;
  o.objective = testing::short_objective();
  o.holdout.clear();
  o.budget = 2;  // the start and the warm start, nothing else
  controller::ControllerConfig smc = controller::builtin_controller_config("smc");
  smc.smc.c1 = 30.0;
  smc.smc.lambda = 0.2;
  o.warm_starts = {smc};
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  ASSERT_EQ(r.cost_history.size(), 2u);
  // gain_min = gain_max in every system reproduces the SMC: the same cost as the SMC itself.
  Objective objective(testing::nominal_plant(), o.objective);
  objective.set_baselines(objective.evaluate(r.start));
  EXPECT_NEAR(r.cost_history[1], objective.cost(smc), 1e-12);
  if (r.cost_history[1] < r.cost_history[0]) {
    EXPECT_EQ(r.best.kind, controller::ControllerKind::smfc);
    EXPECT_EQ(r.best.smfc.c1.gain_min, 30.0);
    EXPECT_EQ(r.best.smfc.c1.gain_max, 30.0);
  }
}

TEST(Tune, RestartsKeepTheLowestOnOneCommonObjective) {
  auto o = short_pi_tuning(60);
  o.objective.scenarios.resize(2);
  o.objective.rig = RigMode::noisy;  // each restart its own noise seed
  o.restarts = 3;
  ProgressCount count;
  o.progress = count.callback(60);
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  EXPECT_TRUE(count.monotone);  // one evaluation count over the restarts
  EXPECT_EQ(s.evaluations, count.last);
  EXPECT_LE(s.evaluations, 60);
  EXPECT_EQ(r.cost_history.size(), static_cast<std::size_t>(s.evaluations));
  ASSERT_EQ(s.restart_costs.size(), 3u);
  for (int k = 1; k <= 3; ++k) {
    const std::string prefix = "restart-" + std::to_string(k) + " ";
    EXPECT_TRUE(std::any_of(s.stages.begin(), s.stages.end(), [&](const StageReport& st) {
      return st.stage.rfind(prefix, 0) == 0;
    })) << s.FullReport();
  }
  const auto lowest = std::min_element(s.restart_costs.begin(), s.restart_costs.end());
  EXPECT_EQ(s.restart_chosen, lowest - s.restart_costs.begin());
  // The common objective: the first restart's noise on validation_noise_draws realisations, the
  // start as every case's yardstick.
  ObjectiveOptions common_options = o.objective;
  ASSERT_EQ(common_options.rig, RigMode::noisy);
  common_options.noise_draws = o.validation_noise_draws;
  Objective common(testing::nominal_plant(), common_options);
  common.set_baselines(common.evaluate(r.start));
  EXPECT_NEAR(common.cost(r.best), *lowest, 1e-12);
  EXPECT_NE(s.BriefReport().find("restart " + std::to_string(s.restart_chosen + 1) + " of 3 kept"), std::string::npos)
      << s.BriefReport();
  const auto metrics = summary_metrics(s);
  EXPECT_TRUE(std::any_of(metrics.begin(), metrics.end(), [&](const SummaryMetric& m) {
    return m.name == "restart.kept" && m.value == s.restart_chosen + 1;
  }));
  // The restarts saw different noise: their results are not all the same point.
  EXPECT_FALSE(s.restart_costs[0] == s.restart_costs[1] && s.restart_costs[1] == s.restart_costs[2]);
}

// The Pareto stage spends what the search left, from its result, against that result: no case
// may get worse by more than the regret allows (mean(r) + w*mean(max(r - 1, 0)) <= 1 against the
// search's own cases), the result is reported on the objective asked for, and the record says
// the stage ran.
TEST(Tune, ParetoStageLowersTheCasesWithoutGivingTheWorstBack) {
  auto o = short_pi_tuning(400);
  o.objective.case_aggregate = CaseAggregate::soft_max;
  o.xtol_rel = 1e-2;  // the search converges well before its budget and leaves the stage some
  o.holdout = {testing::short_objective().scenarios.front()};
  const TuneResult searched = tune(plant::simulated_rig_params(), o);
  ASSERT_LT(searched.summary.evaluations, 400) << searched.summary.FullReport();
  o.pareto_stage = true;
  ProgressCount count;
  o.progress = count.callback(400);
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  EXPECT_TRUE(count.monotone);  // one evaluation count and one budget over both
  EXPECT_LE(s.evaluations, 400);
  EXPECT_EQ(s.pareto_evaluations, s.evaluations - searched.summary.evaluations);
  ASSERT_GT(s.pareto_evaluations, 0);
  EXPECT_LE(s.pareto_cost, 1.0);  // its start, the search's result, scores 1
  EXPECT_TRUE(std::any_of(s.stages.begin(), s.stages.end(), [](const StageReport& st) {
    return st.stage.rfind("pareto ", 0) == 0;
  })) << s.FullReport();
  const std::size_t n = s.tuned_episodes.size();
  ASSERT_EQ(n, searched.summary.tuned_episodes.size());
  double mean = 0.0, loss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ratio = s.tuned_episodes[i].cost / searched.summary.tuned_episodes[i].cost;
    mean += ratio / static_cast<double>(n);
    loss += std::max(ratio - 1.0, 0.0) / static_cast<double>(n);
  }
  EXPECT_LE(mean + o.pareto_regret_weight * loss, 1.0 + 1e-12);
  EXPECT_NEAR(mean + o.pareto_regret_weight * loss, s.pareto_cost, 1e-9);
  // Reported on the soft max the search used, from the same start.
  Objective objective(testing::nominal_plant(), o.objective);
  objective.set_baselines(objective.evaluate(r.start));
  EXPECT_NEAR(objective.cost(r.best), s.best_cost, 1e-12);
  EXPECT_EQ(s.start_cost, searched.summary.start_cost);
  // Held out the same way: the start as it was, the result against the same yardstick.
  EXPECT_EQ(s.start_holdout_cost, searched.summary.start_holdout_cost);
  ObjectiveOptions held = o.objective;
  held.scenarios = o.holdout;
  Objective holdout(testing::nominal_plant(), held);
  holdout.set_baselines(holdout.evaluate(r.start));
  EXPECT_NEAR(holdout.cost(r.best), s.holdout_cost, 1e-12);
  EXPECT_NE(s.BriefReport().find("Pareto stage"), std::string::npos);
  const auto metrics = summary_metrics(s);
  EXPECT_TRUE(std::any_of(metrics.begin(), metrics.end(), [&](const SummaryMetric& m) {
    return m.name == "pareto.evaluations" && m.value == static_cast<double>(s.pareto_evaluations);
  }));
}

// With the rig's noise and restarts, the start's costs stay those the search reported (scored
// at the noise of the restart it kept), against a yardstick of other controllers.
TEST(Tune, ParetoStageKeepsTheStartsCostsWithNoiseAndRestarts) {
  auto o = short_pi_tuning(300);
  o.objective.scenarios.resize(2);
  o.objective.rig = RigMode::noisy;
  o.holdout = {testing::short_objective().scenarios.back()};
  o.baselines = {controller::builtin_controller_config("pi")};
  o.restarts = 2;
  o.xtol_rel = 1e-2;
  const TuneResult searched = tune(plant::simulated_rig_params(), o);
  o.pareto_stage = true;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  ASSERT_GT(r.summary.pareto_evaluations, 0) << r.summary.FullReport();
  EXPECT_EQ(r.summary.start_cost, searched.summary.start_cost);
  EXPECT_EQ(r.summary.start_holdout_cost, searched.summary.start_holdout_cost);
  EXPECT_EQ(r.summary.restart_chosen, searched.summary.restart_chosen);
}

// Nothing left of the budget, no stage: the search's result as it was.
TEST(Tune, ParetoStageIsSkippedWhenTheSearchUsedTheBudget) {
  auto o = short_pi_tuning(12);
  const TuneResult searched = tune(plant::simulated_rig_params(), o);
  ASSERT_EQ(searched.summary.evaluations, 12);
  o.pareto_stage = true;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_EQ(r.summary.pareto_evaluations, 0);
  EXPECT_EQ(r.summary.evaluations, 12);
  EXPECT_EQ(r.best, searched.best);
  EXPECT_EQ(r.summary.best_cost, searched.summary.best_cost);
}

TEST(Tune, HeldOutSetIsScoredAndExposedAsMetrics) {
  auto o = short_pi_tuning(20);
  o.holdout = default_holdout_scenarios();
  ASSERT_EQ(o.holdout.size(), 4u);
  for (auto& h : o.holdout) h.duration_s = 1.5;  // smooth-steps' first move is at 1 s
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  ASSERT_EQ(s.tuned_holdout.size(), 4u);
  EXPECT_EQ(s.tuned_holdout[3].scenario, "smooth-steps-p1.5");
  EXPECT_EQ(s.start_holdout_cost, 1.0) << s.FullReport();  // the start is the held-out baseline too
  EXPECT_EQ(s.holdout_cost, r.best_holdout.cost);
  EXPECT_NEAR(s.generalisation_gap_pct(), s.improvement_pct() - s.holdout_improvement_pct(), 1e-12);
  const auto metrics = summary_metrics(s);
  auto find = [&](const std::string& scenario, const std::string& name) {
    for (const auto& m : metrics)
      if (m.scenario == scenario && m.name == name) return m.value;
    return std::nan("");
  };
  EXPECT_EQ(find("", "cost.holdout.tuned"), s.holdout_cost);
  EXPECT_EQ(find("", "generalisation_gap_pct"), s.generalisation_gap_pct());
  EXPECT_EQ(find("sine-3hz-p1.5", "holdout.iae_ns"), s.tuned_holdout[1].metrics.iae_ns);
  EXPECT_EQ(find("cycloid", "in_sample.rmse_n"), s.tuned_episodes[0].metrics.rmse_n);
  EXPECT_EQ(find("cycloid", "start.in_sample.iae_ns"), s.start_episodes[0].metrics.iae_ns);
  EXPECT_NE(s.FullReport().find("held out"), std::string::npos);
}

// One yardstick: against the reference, a controller's cost does not depend on where its
// tuning started (the same function for every start), and the reference itself scores 1 per case.
TEST(Tune, ReferenceYardstickIsOneFunctionForEveryStart) {
  auto poor = short_pi_tuning(1);  // the start only: its cost is the function's value there
  poor.yardstick = Yardstick::reference;
  auto fair = poor;
  fair.start = controller::builtin_controller_config("pi");  // another start, same function
  const TuneResult a = tune(plant::simulated_rig_params(), poor);
  const TuneResult b = tune(plant::simulated_rig_params(), fair);
  EXPECT_NE(a.summary.start_cost, 1.0);  // not its own yardstick
  EXPECT_LT(b.summary.start_cost, a.summary.start_cost) << "the poor PI must score worse on the shared scale";
  auto self = poor;
  self.start = poor.objective.reference;  // the reference scored against itself: every ratio 1
  EXPECT_NEAR(tune(plant::simulated_rig_params(), self).summary.start_cost, 1.0, 1e-12);
}

// Several baselines: each case's yardstick is the lowest cost any of them has on it, so a
// controller that is one of them scores at least 1 (soft max of ratios >= 1 on the cases it does
// not win) and the per-case best of two scores below both of their own yardsticks.
TEST(Tune, BaselinesTakeThePerCaseBest) {
  auto o = short_pi_tuning(1);
  const auto poor = o.start;
  const auto good = controller::builtin_controller_config("pi");
  o.baselines = {poor, good};
  o.start = good;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  EXPECT_GE(r.summary.start_cost, 1.0 - 1e-12);
  auto against_good = o;
  against_good.baselines = {good};
  EXPECT_NEAR(tune(plant::simulated_rig_params(), against_good).summary.start_cost, 1.0, 1e-12);
  auto bad = o;
  bad.baselines = {controller::ControllerConfig{}};
  bad.baselines[0].pi.kp = std::nan("");
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("baselines[0]"), std::string::npos) << why;
}

// Validation: the candidates (the best in sample, the best of each multi-start local search and
// the refined basin) are scored on the objective's cases plus the validation cases, and the
// lowest wins; the in-sample best stays reported. The basin the later stages refine is the
// multi-start end chosen on the same union, so the polish starts there, not at the in-sample best.
TEST(Tune, ValidationChoosesAmongTheLocalSearchResults) {
  auto o = short_pi_tuning(60);
  sim::Scenario steps = *sim::find_scenario("smooth-steps-p0.5");
  steps.duration_s = 2.0;
  o.validation = {steps};
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  ASSERT_GE(s.candidates, 2) << s.FullReport();  // the best and at least one local search
  EXPECT_TRUE(std::isfinite(s.validation_cost));
  EXPECT_GE(s.best_cost, s.best_in_sample_cost);  // the choice may cost in sample, never gain
  EXPECT_NE(s.FullReport().find("basin refined: " + s.basin), std::string::npos) << s.FullReport();
  // Scored again on the union, the chosen one is at most every multi-start end's cost there.
  auto union_options = o.objective;
  union_options.scenarios.push_back(steps);
  Objective u(testing::nominal_plant(), union_options);
  u.set_baselines(u.evaluate(r.start));
  EXPECT_NEAR(u.cost(r.best), s.validation_cost, 1e-12);
  const Parameterisation p(r.start, o.parameters);
  const StageReport* basin = nullptr;
  const StageReport* polish = nullptr;
  for (const auto& st : s.stages) {
    if (st.stage.rfind("start-", 0) == 0) {
      EXPECT_LE(s.validation_cost, u.cost(p.to_config(st.best_x)) + 1e-12);
    }
    if (st.stage == s.basin) basin = &st;
    if (st.stage == "polish") polish = &st;
  }
  ASSERT_NE(polish, nullptr) << s.FullReport();
  if (basin) {  // the polish started from the chosen basin, so it ends no worse than that basin in sample
    EXPECT_LE(polish->stage_cost, basin->stage_cost + 1e-12);
    EXPECT_LE(s.validation_cost, u.cost(p.to_config(polish->best_x)) + 1e-12);
  }
}

TEST(Tune, ValidationNeverReturnsWorseThanAWarmStart) {
  auto o = short_pi_tuning(40);
  sim::Scenario steps = *sim::find_scenario("smooth-steps-p0.5");
  steps.duration_s = 2.0;
  o.validation = {steps};
  controller::ControllerConfig slow = controller::builtin_controller_config("pi");
  slow.pi.ki *= 0.5;
  o.warm_starts = {controller::builtin_controller_config("pi"), slow};
  o.objective.rig = RigMode::noisy;  // the candidates are scored on validation_noise_draws realisations
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  EXPECT_GE(s.candidates, 3) << s.FullReport();  // the best in sample and both warm starts
  auto union_options = o.objective;
  union_options.scenarios.push_back(steps);
  union_options.noise_draws = o.validation_noise_draws;
  ASSERT_GT(union_options.noise_draws, 1);
  Objective u(testing::nominal_plant(), union_options);
  u.set_baselines(u.evaluate(r.start));
  EXPECT_NEAR(u.cost(r.best), s.validation_cost, 1e-12);
  // Scored on the in-sample and validation cases together, the result is at most every warm start.
  for (const auto& w : o.warm_starts) EXPECT_LE(s.validation_cost, u.cost(w) + 1e-12) << s.FullReport();
  if (s.chosen.rfind("warm start", 0) == 0) {
    EXPECT_GT(s.best_cost, s.best_in_sample_cost - 1e-12);
  }
}

// validation_cases_only: the candidates are scored on the validation cases alone, so the result
// is the warm start or search end that those cases favour, whatever it costs in sample.
TEST(Tune, ValidationOnTheValidationCasesAloneChoosesOnThemAlone) {
  auto o = short_pi_tuning(40);
  sim::Scenario steps = *sim::find_scenario("smooth-steps-p0.5");
  steps.duration_s = 2.0;
  o.validation_cases_only = true;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));  // no validation set to score on
  EXPECT_NE(why.find("validation_cases_only"), std::string::npos) << why;
  o.validation = {steps};
  controller::ControllerConfig slow = controller::builtin_controller_config("pi");
  slow.pi.ki *= 0.5;
  o.warm_starts = {controller::builtin_controller_config("pi"), slow};
  ASSERT_TRUE(o.IsValid(&why)) << why;
  const TuneResult r = tune(plant::simulated_rig_params(), o);
  const TuneSummary& s = r.summary;
  EXPECT_GE(s.candidates, 3) << s.FullReport();
  auto alone = o.objective;
  alone.scenarios = {steps};
  Objective v(testing::nominal_plant(), alone);
  v.set_baselines(v.evaluate(r.start));
  EXPECT_NEAR(v.cost(r.best), s.validation_cost, 1e-12);
  for (const auto& w : o.warm_starts) EXPECT_LE(s.validation_cost, v.cost(w) + 1e-12) << s.FullReport();
  for (const auto& st : s.stages)
    if (st.stage.rfind("start-", 0) == 0) {
      EXPECT_LE(s.validation_cost, v.cost(Parameterisation(r.start, o.parameters).to_config(st.best_x)) + 1e-12);
    }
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
  EXPECT_EQ(r.best_evaluation.cost,
            *std::max_element(r.best_evaluation.variant_costs.begin(), r.best_evaluation.variant_costs.end()));
}

// The stopping rule on the objective's scale (TuneOptions::xtol_rel, polish_min_gain): with the
// rig's noise the default ends converged within a budget that steps of 1e-4 use up (the SMC on
// the short cases: 707 evaluations at 1e-4 on the noise-free model, 399 at the noisy default),
// at a cost that differs from the fine rule's by less than the noise moves it. Without noise
// the zeros resolve to the fine rule, which a deterministic objective keeps paying for.
TEST(Tune, StoppingRuleOnTheObjectivesScaleConvergesWithinTheBudget) {
  TuneOptions fine = short_pi_tuning(600);
  fine.start = controller::builtin_controller_config("smc");
  EXPECT_EQ(stopping_rule(fine).xtol_rel, 1e-4);  // no noise: the fine rule
  EXPECT_EQ(stopping_rule(fine).polish_min_gain, 1e-4);
  TuneOptions coarse = fine;
  coarse.objective.rig = RigMode::noisy;  // the default's zeros resolve by the rig
  const StoppingRule rule = stopping_rule(coarse);
  EXPECT_GT(rule.xtol_rel, 1e-4);
  EXPECT_GT(rule.polish_min_gain, 1e-4);
  coarse.objective.rig = RigMode::model;  // the same objective as fine, the noisy rule given
  coarse.xtol_rel = rule.xtol_rel;
  coarse.polish_min_gain = rule.polish_min_gain;
  const TuneSummary f = tune(plant::simulated_rig_params(), fine).summary;
  const TuneSummary c = tune(plant::simulated_rig_params(), coarse).summary;
  // The fine rule wants more polish rounds than 600 evaluations afford: it ends on the budget,
  // without starting a round that cannot build its model (2 (2n + 1) = 22 evaluations here).
  EXPECT_EQ(f.status, Termination::budget) << f.FullReport();
  EXPECT_LE(f.evaluations, 600);
  EXPECT_GT(f.evaluations, 600 - 22) << f.FullReport();
  EXPECT_EQ(c.status, Termination::converged) << c.FullReport();
  EXPECT_LT(c.evaluations, 600);
  EXPECT_LT(c.best_cost, f.best_cost * 1.02) << c.FullReport();
  for (const auto& st : c.stages) EXPECT_NE(st.stage, "polish-9") << "the polish restarts a handful of times at most";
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
  o = TuneOptions{};
  o.restarts = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("restarts"), std::string::npos);
  o.restarts = 3;
  o.budget = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("budget"), std::string::npos);
  o = TuneOptions{};
  o.pareto_regret_weight = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("pareto_regret_weight"), std::string::npos);
  o = TuneOptions{};
  o.xtol_rel = -1e-3;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("xtol_rel"), std::string::npos);
  o = TuneOptions{};
  o.polish_min_gain = 1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("polish_min_gain"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::tune
