// The unit-box parameterisation: every point of the box is a valid controller, the map is a
// bijection on the box (vector -> config -> vector), breakpoint order holds by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/parameterisation.hpp"

namespace pneuforce::tune {
namespace {

using controller::builtin_controller_config;
using controller::ControllerConfig;

std::vector<double> random_point(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> t(static_cast<std::size_t>(n));
  for (double& v : t) v = u(rng);
  return t;
}

void expect_round_trip(const Parameterisation& p, const std::vector<double>& t) {
  const ControllerConfig c = p.to_config(t);
  std::string why;
  ASSERT_TRUE(c.IsValid(&why)) << why;
  const std::vector<double> back = p.to_vector(c);
  ASSERT_EQ(back.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) EXPECT_NEAR(back[i], t[i], 1e-9) << p.coordinates()[i].name;
}

TEST(StickBreaking, KeepsOrderAndGapForEveryPoint) {
  const double g = 0.05;
  for (double t1 : {0.0, 0.2, 0.5, 1.0})
    for (double t2 : {0.0, 0.3, 0.7, 1.0}) {
      const auto [b1, b2] = breakpoints_from_box(t1, t2, g);
      EXPECT_GE(b1, g - 1e-15);
      EXPECT_GE(b2 - b1, g - 1e-15);
      EXPECT_GE(1.0 - b2, g - 1e-15);
      const auto [s1, s2] = box_from_breakpoints(b1, b2, g);
      EXPECT_NEAR(s1, t1, 1e-12);
      EXPECT_NEAR(s2, t2, 1e-12);
    }
  const auto [u1, u2] = box_from_breakpoints(1.0 / 3.0, 2.0 / 3.0, g);
  EXPECT_NEAR(u1, (1.0 / 3.0 - g) / (1.0 - 4.0 * g), 1e-12);
  EXPECT_NEAR(u2, 0.5, 1e-12);  // the uniform partition: b2 in the middle of its room
}

TEST(Parameterisation, SmfcEveryBoxPointIsValidAndRoundTrips) {
  const Parameterisation p(builtin_controller_config("smfc"), ParameterSelection{});
  // 4 systems x (scale + 2 + 2 breakpoints + gain_max + gain_min) + eps.
  EXPECT_EQ(p.dimension(), 4 * 7 + 1);
  std::mt19937_64 rng(7);
  for (int i = 0; i < 500; ++i) expect_round_trip(p, random_point(rng, p.dimension()));
  for (double corner : {0.0, 1.0})
    expect_round_trip(p, std::vector<double>(static_cast<std::size_t>(p.dimension()), corner));
}

TEST(Parameterisation, StartConfigMapsBackToItself) {
  const ControllerConfig start = builtin_controller_config("smfc");
  const Parameterisation p(start, ParameterSelection{});
  std::string why;
  ASSERT_TRUE(p.contains(start, &why)) << why;
  const ControllerConfig again = p.to_config(p.to_vector(start));
  EXPECT_NEAR(again.smfc.c1.gain_max, start.smfc.c1.gain_max, 1e-12);
  EXPECT_NEAR(again.smfc.c1.gain_min, start.smfc.c1.gain_min, 1e-12);
  EXPECT_NEAR(again.smfc.valve[0].alpha2.in_b1, start.smfc.valve[0].alpha2.in_b1, 1e-12);
  EXPECT_NEAR(again.smfc.valve[0].lambda.out_b2, start.smfc.valve[0].lambda.out_b2, 1e-12);
  EXPECT_NEAR(again.smfc.eps, start.smfc.eps, 1e-9);
  EXPECT_EQ(again.smfc.valve[1], again.smfc.valve[0]);  // shared tuners read consistently
}

TEST(Parameterisation, BreakpointsOrderedWithMinimumGapEverywhere) {
  ParameterSelection sel;
  sel.min_gap = 0.1;
  const Parameterisation p(builtin_controller_config("smfc"), sel);
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200; ++i) {
    const ControllerConfig c = p.to_config(random_point(rng, p.dimension()));
    for (const auto* f : {&c.smfc.c1, &c.smfc.valve[0].alpha1, &c.smfc.valve[0].alpha2, &c.smfc.valve[0].lambda}) {
      EXPECT_GE(f->in_b1, 0.1 - 1e-12);
      EXPECT_GE(f->in_b2 - f->in_b1, 0.1 - 1e-12);
      EXPECT_LE(f->in_b2, 0.9 + 1e-12);
      EXPECT_GE(f->out_b2 - f->out_b1, 0.1 - 1e-12);
      EXPECT_LE(f->gain_min, f->gain_max);
    }
  }
}

TEST(Parameterisation, GainsAreLogScaled) {
  ParameterSelection sel;
  sel.c1 = sel.alpha1 = sel.lambda = SystemSelection{false, false, false, false, false};
  sel.alpha2 = SystemSelection{false, false, false, false, true};
  sel.eps = false;
  const Parameterisation p(builtin_controller_config("smfc"), sel);
  ASSERT_EQ(p.dimension(), 1);
  EXPECT_EQ(p.coordinates()[0].name, "valve1.alpha2.gain_max");
  EXPECT_EQ(p.coordinates()[0].scale, CoordinateScale::log);
  const double lo = p.to_config(std::vector<double>{0.0}).smfc.valve[0].alpha2.gain_max;
  const double mid = p.to_config(std::vector<double>{0.5}).smfc.valve[0].alpha2.gain_max;
  const double hi = p.to_config(std::vector<double>{1.0}).smfc.valve[0].alpha2.gain_max;
  EXPECT_NEAR(mid, std::sqrt(lo * hi), 1e-12 * hi);  // geometric midpoint
  // Clamped outside the box, never invalid.
  const ControllerConfig outside = p.to_config(std::vector<double>{7.0});
  EXPECT_DOUBLE_EQ(outside.smfc.valve[0].alpha2.gain_max, hi);
}

TEST(Parameterisation, ATunerOnTheReferenceRateHasItsScaleInNewtonsPerSecond) {
  ControllerConfig start = builtin_controller_config("smfc");
  start.smfc.valve[0].lambda.input = start.smfc.valve[1].lambda.input = controller::TunerInput::reference_rate;
  start.smfc.valve[0].lambda.input_scale = start.smfc.valve[1].lambda.input_scale = 500.0;
  ParameterSelection sel;
  sel.c1 = sel.alpha1 = sel.alpha2 = SystemSelection{false, false, false, false, false};
  sel.lambda = SystemSelection{true, false, false, false, false};
  sel.eps = false;
  const Parameterisation p(start, sel);
  ASSERT_EQ(p.dimension(), 1);
  EXPECT_EQ(p.coordinates()[0].name, "valve1.lambda.input_scale");
  EXPECT_EQ(p.coordinates()[0].unit, "N/s");
  EXPECT_EQ(p.coordinates()[0].lower, 10.0);
  EXPECT_EQ(p.coordinates()[0].upper, 1.0e4);
  // The input itself is not a coordinate: every point keeps the start's.
  const ControllerConfig c = p.to_config(std::vector<double>{0.25});
  EXPECT_EQ(c.smfc.valve[0].lambda.input, controller::TunerInput::reference_rate);
  EXPECT_EQ(c.smfc.c1.input, controller::TunerInput::paper);
  expect_round_trip(p, std::vector<double>{0.25});
}

TEST(Parameterisation, SeparateValvesDoubleTheValveCoordinates) {
  ParameterSelection sel;
  sel.share_valves = false;
  sel.beta = true;
  const Parameterisation p(builtin_controller_config("smfc"), sel);
  EXPECT_EQ(p.dimension(), 7 + 2 * (3 * 7 + 2) + 1);
  std::mt19937_64 rng(3);
  const auto t = random_point(rng, p.dimension());
  const ControllerConfig c = p.to_config(t);
  EXPECT_FALSE(c.smfc.share_valve_tuners);
  EXPECT_NE(c.smfc.valve[0].alpha1, c.smfc.valve[1].alpha1);
  expect_round_trip(p, t);
}

TEST(Parameterisation, BaselinesPiAndSmc) {
  const Parameterisation pi(builtin_controller_config("pi"), ParameterSelection{});
  ASSERT_EQ(pi.dimension(), 2);
  EXPECT_EQ(pi.coordinates()[0].name, "kp");
  EXPECT_EQ(pi.coordinates()[1].name, "ki");
  const Parameterisation smc(builtin_controller_config("smc"), ParameterSelection{});
  ASSERT_EQ(smc.dimension(), 5);  // c1, alpha1, alpha2, lambda, eps
  std::mt19937_64 rng(5);
  for (int i = 0; i < 100; ++i) {
    expect_round_trip(pi, random_point(rng, 2));
    expect_round_trip(smc, random_point(rng, 5));
  }
  std::string why;
  EXPECT_TRUE(pi.contains(builtin_controller_config("pi"), &why)) << why;
  EXPECT_TRUE(smc.contains(builtin_controller_config("smc"), &why)) << why;
}

TEST(Parameterisation, BoundOverridesAreCheckedByName) {
  ParameterSelection sel;
  sel.bounds["kp"] = {1e-4, 1e-2};
  const Parameterisation pi(builtin_controller_config("pi"), sel);
  EXPECT_DOUBLE_EQ(pi.to_config(std::vector<double>{0.0, 0.0}).pi.kp, 1e-4);
  sel.bounds["kq"] = {1e-4, 1e-2};
  EXPECT_THROW(Parameterisation(builtin_controller_config("pi"), sel), InputError);
  ParameterSelection neg;
  neg.bounds["kp"] = {-1.0, 1.0};  // log scale needs positive bounds
  EXPECT_THROW(Parameterisation(builtin_controller_config("pi"), neg), InputError);
  ParameterSelection gap;
  gap.min_gap = 0.3;
  EXPECT_THROW(Parameterisation(builtin_controller_config("smfc"), gap), InputError);
}

TEST(Parameterisation, ContainsRefusesAConfigOutsideTheBox) {
  const Parameterisation p(builtin_controller_config("smfc"), ParameterSelection{});
  ControllerConfig c = builtin_controller_config("smfc");
  c.smfc.valve[0].alpha2.gain_max = 10.0;  // far above the documented upper bound
  std::string why;
  EXPECT_FALSE(p.contains(c, &why));
  EXPECT_NE(why.find("valve1.alpha2.gain_max"), std::string::npos) << why;
}

}  // namespace
}  // namespace pneuforce::tune
