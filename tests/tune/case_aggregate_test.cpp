// The case aggregate does not trade cases away (docs/tuning.md, "Objective: cases"): a candidate
// that improves five cases and worsens one costs more than the start unless the five gains are
// (1 + regret_weight) times the loss; the plain mean takes the trade much earlier. And with the
// start as baseline the start scores exactly 1 in the real objective.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "pneuforce/tune/objective.hpp"
#include "tune_test_support.hpp"

namespace pneuforce::tune {
namespace {

// Five cases better by `gain` (ratio 1 - gain), one worse by `loss` (ratio 1 + loss).
double trade(CaseAggregate a, double gain, double loss, double w = 4.0, double t = 0.05) {
  const std::array<double, 6> r = {1 - gain, 1 - gain, 1 - gain, 1 - gain, 1 - gain, 1 + loss};
  return aggregate_cases(r, a, w, t);
}

TEST(CaseAggregate, RegretRefusesToTradeOneCaseForFive) {
  // 10 % better on five cases, 20 % worse on one: the mean calls it a 5 % improvement.
  EXPECT_LT(trade(CaseAggregate::mean, 0.10, 0.20), 1.0);
  EXPECT_GT(trade(CaseAggregate::regret, 0.10, 0.20), 1.0);
  EXPECT_GT(trade(CaseAggregate::soft_max, 0.10, 0.20), 1.0);
  EXPECT_GT(trade(CaseAggregate::geometric, 0.10, 0.20), 1.0);
  // The exact boundary of the regret aggregate: 5 gain = (1 + w) loss.
  for (double w : {1.0, 4.0, 9.0})
    for (double gain : {0.02, 0.1, 0.3}) {
      const double boundary = 5.0 * gain / (1.0 + w);
      EXPECT_GT(trade(CaseAggregate::regret, gain, 1.01 * boundary, w), 1.0) << w << " " << gain;
      EXPECT_LT(trade(CaseAggregate::regret, gain, 0.99 * boundary, w), 1.0) << w << " " << gain;
    }
  // Nothing worse than the start: regret is the mean, and a uniform improvement is preferred.
  EXPECT_DOUBLE_EQ(trade(CaseAggregate::regret, 0.1, -0.1), trade(CaseAggregate::mean, 0.1, -0.1));
}

// Below the yardstick the geometric aggregate counts a relative gain the same on every case: the
// soft max (T = 0.05) sees only the case nearest the yardstick, and the mean weighs a case by how
// far below the yardstick it already is. Measured in docs/tuning.md: with the hand-set reference
// as yardstick the ratios spread from 0.2 to 0.8, and the soft max left all but one case free.
TEST(CaseAggregate, GeometricCountsARelativeGainTheSameOnEveryCase) {
  const std::array<double, 3> r = {0.2, 0.5, 0.8};
  auto with_gain = [&](CaseAggregate a, std::size_t k) {
    std::array<double, 3> g = r;
    g[k] *= 0.9;
    return aggregate_cases(r, a, 4.0, 0.05) - aggregate_cases(g, a, 4.0, 0.05);
  };
  EXPECT_NEAR(with_gain(CaseAggregate::geometric, 0), with_gain(CaseAggregate::geometric, 2), 1e-15);
  EXPECT_GT(with_gain(CaseAggregate::geometric, 0), 0.0);
  EXPECT_LT(with_gain(CaseAggregate::soft_max, 0), 1e-5 * with_gain(CaseAggregate::soft_max, 2));
  EXPECT_NEAR(with_gain(CaseAggregate::mean, 2) / with_gain(CaseAggregate::mean, 0), 4.0, 1e-12);
  // The geometric mean of the ratios, exactly, while no case is worse than the yardstick.
  EXPECT_NEAR(aggregate_cases(r, CaseAggregate::geometric, 4.0, 0.05), std::cbrt(0.2 * 0.5 * 0.8), 1e-15);
}

TEST(CaseAggregate, SoftMaxIsBetweenTheMeanAndTheWorstCase) {
  const std::array<double, 4> r = {0.5, 0.7, 0.9, 1.3};
  const double mean = aggregate_cases(r, CaseAggregate::mean, 0, 1);
  for (double t : {0.01, 0.05, 0.2, 1.0, 10.0}) {
    const double s = aggregate_cases(r, CaseAggregate::soft_max, 0, t);
    EXPECT_GE(s, mean);
    EXPECT_LE(s, 1.3);
  }
  EXPECT_NEAR(aggregate_cases(r, CaseAggregate::soft_max, 0, 1e-3), 1.3 - 1e-3 * std::log(4.0), 1e-9);
  // A failed case (ratio 1e3) does not overflow.
  const std::array<double, 2> failed = {1.0, 1e3};
  EXPECT_TRUE(std::isfinite(aggregate_cases(failed, CaseAggregate::soft_max, 0, 1e-4)));
}

// soft_max_mean_weight w adds w*mean(r) to the soft max and divides by 1 + w: the start still
// scores 1, a case below the worst now has a slope of its own, and the trade of five cases 10 %
// better for one 20 % worse is still refused (measured in docs/tuning.md and not kept as the
// default: it did not tune a better controller).
TEST(CaseAggregate, SoftMaxMeanWeightKeepsTheStartAtOneAndStillRefusesTheTrade) {
  const std::array<double, 6> start = {1, 1, 1, 1, 1, 1};
  const std::array<double, 3> r = {0.2, 0.5, 0.8};
  const std::array<double, 3> second_better = {0.2, 0.45, 0.8};
  auto gain_on_the_second_case = [&](double w) {
    return aggregate_cases(r, CaseAggregate::soft_max, 0, 0.05, w) -
           aggregate_cases(second_better, CaseAggregate::soft_max, 0, 0.05, w);
  };
  const double soft_max_alone = gain_on_the_second_case(0.0);
  EXPECT_LT(soft_max_alone, 1e-4);  // a case 0.3 below the worst has a weight of about e^-6
  for (double w : {0.0, 0.3, 1.0}) {
    EXPECT_NEAR(aggregate_cases(start, CaseAggregate::soft_max, 0, 0.05, w), 1.0, 1e-12) << w;
    const std::array<double, 6> traded = {0.9, 0.9, 0.9, 0.9, 0.9, 1.2};
    EXPECT_GT(aggregate_cases(traded, CaseAggregate::soft_max, 0, 0.05, w), 1.0) << w;
    // The mean's share: 0.05 / 3 per unit of w, the whole divided by 1 + w.
    EXPECT_NEAR(gain_on_the_second_case(w), (soft_max_alone + w * 0.05 / 3.0) / (1.0 + w), 1e-12) << w;
  }
  EXPECT_GT(gain_on_the_second_case(0.3), 40.0 * soft_max_alone);
}

TEST(CaseAggregate, WithTheStartAsBaselineTheStartScoresOne) {
  for (CaseAggregate a :
       {CaseAggregate::mean, CaseAggregate::regret, CaseAggregate::soft_max, CaseAggregate::geometric}) {
    ObjectiveOptions o = testing::short_objective();
    o.case_aggregate = a;
    Objective objective(testing::nominal_plant(), o);
    const auto start = controller::builtin_controller_config("smc");
    Evaluation ev = objective.evaluate(start);
    const double raw = ev.cost;
    objective.set_baselines(ev);
    objective.aggregate(ev);
    EXPECT_NEAR(ev.cost, 1.0, 1e-12) << to_string(a);
    EXPECT_NEAR(objective.cost(start), 1.0, 1e-12) << to_string(a);
    EXPECT_NE(raw, 1.0);
    // A controller worse than the start on every case costs more than 1 whatever the aggregate.
    auto worse = controller::builtin_controller_config("pi");  // a PI twenty times too slow
    worse.pi.kp *= 0.05;
    worse.pi.ki *= 0.05;
    const Evaluation w = objective.evaluate(worse);
    bool all_worse = true;
    for (std::size_t i = 0; i < w.episodes.size(); ++i)
      all_worse = all_worse && w.episodes[i].cost > ev.episodes[i].cost;
    ASSERT_TRUE(all_worse) << "the slow PI was meant to be worse on every case";
    EXPECT_GT(w.cost, 1.0) << to_string(a);
  }
  EXPECT_EQ(parse_case_aggregate("soft_max"), CaseAggregate::soft_max);
  EXPECT_EQ(parse_case_aggregate("geometric"), CaseAggregate::geometric);
  EXPECT_FALSE(parse_case_aggregate("max").has_value());
}

}  // namespace
}  // namespace pneuforce::tune
