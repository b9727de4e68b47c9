// The supervisor's checks one by one, on hand-made samples.
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/rig/supervisor.hpp"

namespace pneuforce::rig {
namespace {

RigSample healthy(double t, double f = 100.0) {
  RigSample s;
  s.t = t;
  s.f = f;
  s.p1 = 3.5e5 + 1000.0 * std::sin(1000.0 * t);  // a little noise so nothing looks frozen
  s.p2 = 3.0e5 + 1000.0 * std::cos(1300.0 * t);
  s.x = 0.045;
  return s;
}

TEST(Supervisor, HealthySamplesPass) {
  Supervisor sv(Limits{}, 1e-3, false);
  sv.reset({});
  for (int k = 0; k < 1000; ++k) ASSERT_FALSE(sv.check_sample(healthy(k * 1e-3, 100.0 + std::sin(k))));
}

TEST(Supervisor, TripsOnForceAndPressureLimits) {
  Limits l;
  Supervisor sv(l, 1e-3, false);
  sv.reset({});
  EXPECT_EQ(sv.check_sample(healthy(0.0, 400.5)).trip, Trip::force_high);
  EXPECT_EQ(sv.check_sample(healthy(0.0, -25.0)).trip, Trip::force_low);
  RigSample s = healthy(0.0);
  s.p1 = 7.6e5;
  const TripEvent e = sv.check_sample(s);
  EXPECT_EQ(e.trip, Trip::p1_high);
  EXPECT_DOUBLE_EQ(e.value, 7.6e5);
  EXPECT_DOUBLE_EQ(e.limit, 7.5e5);
  s = healthy(0.0);
  s.p2 = 8e5;
  EXPECT_EQ(sv.check_sample(s).trip, Trip::p2_high);
  EXPECT_NE(describe(e).find("p1-high: p1 = 760000 Pa over its limit 750000 Pa"), std::string::npos) << describe(e);
}

TEST(Supervisor, TripsOnNanSaturationAndFrozenValues) {
  Limits l;
  l.frozen_periods = 10;
  Supervisor sv(l, 1e-3, false);
  sv.reset({});
  RigSample s = healthy(0.0);
  s.x = std::nan("");
  TripEvent e = sv.check_sample(s);
  EXPECT_EQ(e.trip, Trip::sensor_nan);
  EXPECT_EQ(e.sensor, kPositionBit);
  s = healthy(0.0);
  s.saturated = kP2Bit;
  e = sv.check_sample(s);
  EXPECT_EQ(e.trip, Trip::sensor_saturated);
  EXPECT_EQ(e.sensor, kP2Bit);

  sv.reset({});
  for (int k = 0; k < 9; ++k) ASSERT_FALSE(sv.check_sample(healthy(k * 1e-3, 123.0))) << k;
  e = sv.check_sample(healthy(9e-3, 123.0));  // the tenth identical force reading
  EXPECT_EQ(e.trip, Trip::sensor_frozen);
  EXPECT_EQ(e.sensor, kForceBit);
}

TEST(Supervisor, SupplyLossMeasuredOrFromCollapsingChambers) {
  Limits l;
  Supervisor measured(l, 1e-3, true);
  measured.reset({});
  RigSample s = healthy(0.0);
  s.ps = 6e5;
  EXPECT_FALSE(measured.check_sample(s));
  s.ps = 3e5;
  EXPECT_EQ(measured.check_sample(s).trip, Trip::supply_loss);
  s.ps = std::nan("");
  EXPECT_EQ(measured.check_sample(s).trip, Trip::sensor_nan);

  l.collapse_periods = 5;
  Supervisor unmeasured(l, 1e-3, false);
  unmeasured.reset({});
  for (int k = 0; k < 4; ++k) {
    RigSample c = healthy(k * 1e-3);
    c.p1 = 1.2e5 + k;
    c.p2 = 1.1e5 + k;
    ASSERT_FALSE(unmeasured.check_sample(c));
  }
  RigSample c = healthy(4e-3);
  c.p1 = 1.2e5 + 9;
  c.p2 = 1.1e5;
  EXPECT_EQ(unmeasured.check_sample(c).trip, Trip::supply_loss);
}

TEST(Supervisor, RateLimitsAndRefusesNonFiniteCommands) {
  Limits l;
  l.command_rate_per_s = 200.0;  // 0.2 per period
  Supervisor sv(l, 1e-3, false);
  sv.reset({0.0, 0.0});
  RigCommand c{1.0, -3.0};
  EXPECT_FALSE(sv.limit_command(&c, 0.0));
  EXPECT_DOUBLE_EQ(c.u1, 0.2);
  EXPECT_DOUBLE_EQ(c.u2, -0.2);
  c = {1.0, -3.0};
  sv.limit_command(&c, 1e-3);
  EXPECT_DOUBLE_EQ(c.u1, 0.4);
  c = {std::nan(""), 0.0};
  EXPECT_EQ(sv.limit_command(&c, 2e-3).trip, Trip::command_nan);
}

TEST(Supervisor, ValveThatDoesNotMoveItsChamberTrips) {
  Limits l;
  l.valve_check_periods = 50;
  Supervisor sv(l, 1e-3, false);
  sv.reset({});
  // Valve 1 told to fill for 49 periods while p1 stays put: not yet.
  RigSample s = healthy(0.0);
  s.p1 = 3.0e5;
  for (int k = 0; k < 49; ++k) ASSERT_FALSE(sv.check_valves(s, {0.9, 0.0}));
  const TripEvent e = sv.check_valves(s, {0.9, 0.0});
  EXPECT_EQ(e.trip, Trip::valve_stuck);
  EXPECT_EQ(e.sensor, 1u);
  // A chamber that does rise passes; one already at supply is not expected to rise.
  sv.reset({});
  for (int k = 0; k < 200; ++k) {
    s.p1 = 3.0e5 + 500.0 * k;
    ASSERT_FALSE(sv.check_valves(s, {0.9, 0.0}));
  }
  s.p1 = 5.8e5;
  for (int k = 0; k < 200; ++k) ASSERT_FALSE(sv.check_valves(s, {0.9, 0.0}));
}

TEST(Supervisor, ConsecutiveOverruns) {
  Limits l;
  l.max_consecutive_overruns = 3;
  Supervisor sv(l, 1e-3, false);
  EXPECT_FALSE(sv.check_overruns(2, 0.0));
  EXPECT_EQ(sv.check_overruns(3, 0.0).trip, Trip::overruns);
}

TEST(Supervisor, TripNamesAreStable) {
  EXPECT_STREQ(trip_name(Trip::sensor_frozen), "sensor-frozen");
  EXPECT_STREQ(trip_name(Trip::sigterm), "SIGTERM");
  EXPECT_STREQ(trip_name(Trip::valve_stuck), "valve-stuck");
}

}  // namespace
}  // namespace pneuforce::rig
