// The smooth-steps validation reference: its levels, and its derivatives (up to the jerk, which
// the equivalent control's preview uses) against central differences of the level below.
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::sim {
namespace {

TEST(SmoothSteps, HoldsItsLevelsBetweenTransitions) {
  const Scenario s = *find_scenario("smooth-steps");
  EXPECT_EQ(s.shape, ReferenceShape::smooth_steps);
  EXPECT_DOUBLE_EQ(s.duration_s, 6.0);
  EXPECT_DOUBLE_EQ(s.at(0.0).f, s.f0_n);  // the episode starts in contact at the first level
  for (std::size_t k = 0; k < s.step_levels_n.size(); ++k) {
    const double t = static_cast<double>(k) * s.hold_s + 0.5 * (s.hold_s + s.transition_s);  // after the move
    const controller::Reference r = s.at(t);
    EXPECT_DOUBLE_EQ(r.f, s.step_levels_n[k]) << t;
    EXPECT_EQ(r.df, 0.0);
    EXPECT_EQ(r.dddf, 0.0);
  }
  // Halfway through a move the septic step is at half the jump (35/16 - 84/32 + 70/64 - 20/128).
  EXPECT_NEAR(s.at(1.0 + 0.5 * s.transition_s).f, 0.5 * (50.0 + 150.0), 1e-9);
  EXPECT_DOUBLE_EQ(s.at(100.0).f, s.step_levels_n.back());
  EXPECT_DOUBLE_EQ(find_scenario("smooth-steps-p1.5")->payload_kg, 1.5);
}

TEST(SmoothSteps, DerivativesMatchCentralDifferencesAndAreContinuous) {
  const Scenario s = *find_scenario("smooth-steps");
  const double h = 1e-5;
  for (double t = 0.9; t < 4.5; t += 0.0173) {
    const controller::Reference a = s.at(t - h), b = s.at(t + h), r = s.at(t);
    const double scale = 1.0 + std::abs(r.df);
    EXPECT_NEAR((b.f - a.f) / (2 * h), r.df, 1e-4 * scale) << t;
    EXPECT_NEAR((b.df - a.df) / (2 * h), r.ddf, 1e-3 * (1.0 + std::abs(r.ddf))) << t;
    EXPECT_NEAR((b.ddf - a.ddf) / (2 * h), r.dddf, 1e-2 * (1.0 + std::abs(r.dddf))) << t;
  }
  // At both ends of a transition the rate, its rate and the jerk vanish: no jump for a
  // feedforward built on them.
  for (double t : {2.0, 2.0 + s.transition_s}) {
    for (double d : {-1e-7, 1e-7}) {
      const controller::Reference r = s.at(t + d);
      EXPECT_NEAR(r.df, 0.0, 1e-3) << t + d;
      EXPECT_NEAR(r.ddf, 0.0, 1e-1) << t + d;
      // The jerk's peak is ~1e4 N/s^3 here; 0.1 us from the end it is below 5 (slope 840 jump/T^4).
      EXPECT_NEAR(r.dddf, 0.0, 5.0) << t + d;
    }
  }
}

}  // namespace
}  // namespace pneuforce::sim
