// The SMC and SMFC: the law of eq. 9 against an independent restatement, the tuners, the valve
// signs, allocation-free and deterministic steps, and the sign convention in closed loop.
#include <cmath>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/sliding_mode.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {
namespace {

Measurement at(double t, double f) {
  Measurement m;
  m.t = t;
  m.f = f;
  m.x = 0.04 + f / 1.0e4;
  return m;
}

Reference ref(double t) {
  Reference r;
  r.f = 150.0 - 100.0 * std::cos(2.0 * M_PI * 0.5 * t);
  r.df = 100.0 * M_PI * std::sin(M_PI * t);
  r.has_derivatives = true;
  return r;
}

// A noisy force sequence so that every branch of the law is visited.
template <class Fn>
void drive(Controller& c, int steps, Fn&& on_step) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 15.0);
  c.reset(at(0.0, 50.0), ref(0.0));
  for (int k = 1; k <= steps; ++k) {
    const double t = k * 1e-3;
    const Measurement m = at(t, ref(t).f + noise(rng) + 30.0 * std::sin(7.0 * t));
    const Command u = c.step(m, ref(t));
    on_step(u);
  }
}

// Eq. 9 written out once more, independently of sliding_law(). The boundary layer (eps > 0)
// blends alpha and beta by sat(s/eps): phi*x = alpha*x where s*x >= eps*|x|, beta*x where
// s*x <= -eps*|x|, linear in s in between.
double expected_law(double idf, double df, double s, double a1, double a2, double b1, double b2, double lambda,
                    double eps, SwitchingMode mode = SwitchingMode::boundary_layer) {
  const double sw = eps > 0.0 ? std::max(-1.0, std::min(1.0, s / eps)) : (s > 0 ? 1.0 : s < 0 ? -1.0 : 0.0);
  if (mode == SwitchingMode::boundary_layer && eps > 0.0) {
    const double w = 0.5 * (1.0 + sw);  // weight of alpha where x > 0
    auto term = [&](double a, double b, double x) {
      return x >= 0.0 ? (w * a + (1 - w) * b) * x : (w * b + (1 - w) * a) * x;
    };
    return term(a1, b1, idf) + term(a2, b2, df) + lambda * sw;
  }
  const double phi1 = (s * idf > 0.0) ? a1 : b1;
  const double phi2 = (s * df > 0.0) ? a2 : b2;
  return phi1 * idf + phi2 * df + lambda * sw;
}

class SmfcLaw : public ::testing::TestWithParam<SwitchingMode> {};

TEST_P(SmfcLaw, StepFollowsEquationNineWithTheTunedGains) {
  SmfcConfig config;
  config.switching = GetParam();
  config.share_valve_tuners = false;
  config.valve[1].alpha2.gain_max = 0.003;
  config.valve[1].lambda.in_b1 = 0.1;
  config.valve[1].beta.ratio2 = 0.5;
  SmfcController c(config);
  int checked = 0, clamped = 0;
  drive(c, 3000, [&](const Command& u) {
    const Internals& in = c.internals();
    EXPECT_DOUBLE_EQ(in.s, in.c1 * in.idf + in.df);
    EXPECT_EQ(in.c1, c.c1_tuner().gain(in.idf));
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(in.alpha1[i], c.alpha1_tuner(i).gain(in.idf));
      EXPECT_EQ(in.alpha2[i], c.alpha2_tuner(i).gain(in.df));
      EXPECT_EQ(in.lambda[i], c.lambda_tuner(i).gain(in.s));
      const BetaConfig& b = config.valve[i].beta;
      const double law = expected_law(in.idf, in.df, in.s, in.alpha1[i], in.alpha2[i], b.ratio1 * in.alpha1[i],
                                      b.ratio2 * in.alpha2[i], in.lambda[i], config.eps, config.switching);
      const double sigma = i == 0 ? 1.0 : -1.0;
      const double expected = std::max(-1.0, std::min(1.0, sigma * law));
      EXPECT_NEAR(i == 0 ? u.u1 : u.u2, expected, 1e-15);
      clamped += std::fabs(expected) == 1.0;
      ++checked;
    }
  });
  EXPECT_EQ(checked, 6000);
  EXPECT_LT(clamped, checked);  // the law, not only the clamp, was exercised
}

INSTANTIATE_TEST_SUITE_P(BothSwitchingModes, SmfcLaw,
                         ::testing::Values(SwitchingMode::boundary_layer, SwitchingMode::sign));

TEST(Switching, BoundaryLayerIsContinuousAtZeroAndTheSignModeJumps) {
  ValveGains g{0.04, 0.0005, -0.02, -0.0005, 0.1};
  const double idf = 3.0, df = -12.0, eps = 50.0;
  const double tiny = 1e-9;
  const double smooth_gap = std::fabs(sliding_law(g, idf, df, tiny, eps) - sliding_law(g, idf, df, -tiny, eps));
  EXPECT_LT(smooth_gap, 1e-10);
  EXPECT_NEAR(sliding_law(g, idf, df, 0.0, eps), 0.5 * (0.04 - 0.02) * idf + 0.0 * df, 1e-15);
  // The paper's form jumps by (alpha - beta)*|x| summed over both terms at s = 0.
  const double jump = std::fabs(sliding_law(g, idf, df, tiny, eps, SwitchingMode::sign) -
                                sliding_law(g, idf, df, -tiny, eps, SwitchingMode::sign));
  EXPECT_NEAR(jump, (0.04 + 0.02) * idf + (0.0005 + 0.0005) * 12.0, 1e-9);
  // Outside the layer both modes are the paper's law.
  for (double s : {-80.0, -50.0, 50.0, 200.0})
    EXPECT_DOUBLE_EQ(sliding_law(g, idf, df, s, eps), sliding_law(g, idf, df, s, eps, SwitchingMode::sign)) << s;
  // A Lipschitz bound across the layer: no step anywhere in s.
  double worst = 0.0;
  for (double s = -60.0; s < 60.0; s += 0.01)
    worst = std::max(worst, std::fabs(sliding_law(g, idf, df, s + 0.01, eps) - sliding_law(g, idf, df, s, eps)));
  EXPECT_LT(worst, 0.01 * ((0.04 + 0.02) * idf + 0.001 * 12.0 + 0.1) / (2.0 * eps) * 2.0 + 1e-12);
  // eps = 0 is sgn in both modes.
  EXPECT_EQ(sliding_law(g, idf, df, 1.0, 0.0), sliding_law(g, idf, df, 1.0, 0.0, SwitchingMode::sign));
}

TEST(Smfc, SharedTunersGiveMirroredCommands) {
  SmfcController c(SmfcConfig{});
  drive(c, 2000, [&](const Command& u) {
    EXPECT_EQ(u.u2, -u.u1);
    EXPECT_EQ(c.internals().alpha1[1], c.internals().alpha1[0]);
    EXPECT_EQ(c.internals().lambda[1], c.internals().lambda[0]);
  });
}

TEST(Smfc, ConstantTunersReduceToTheSmc) {
  // gain_min == gain_max makes every tuner a constant: the SMFC must then be the SMC.
  SmcConfig smc;
  SmfcConfig smfc;
  smfc.eps = smc.eps;
  auto constant = [](double v) {
    FuzzySystemConfig f;
    f.gain_min = f.gain_max = v;
    return f;
  };
  smfc.c1 = constant(smc.c1);
  smfc.valve[0].alpha1 = constant(smc.alpha1);
  smfc.valve[0].alpha2 = constant(smc.alpha2);
  smfc.valve[0].lambda = constant(smc.lambda);
  SmcController a(smc);
  SmfcController b(smfc);
  std::vector<Command> ua, ub;
  drive(a, 2000, [&](const Command& u) { ua.push_back(u); });
  drive(b, 2000, [&](const Command& u) { ub.push_back(u); });
  ASSERT_EQ(ua.size(), ub.size());
  for (std::size_t k = 0; k < ua.size(); ++k) {
    EXPECT_DOUBLE_EQ(ua[k].u1, ub[k].u1) << k;
    EXPECT_DOUBLE_EQ(ua[k].u2, ub[k].u2) << k;
  }
}

TEST(Smfc, ATunerOnTheReferenceRateFollowsItAndNotTheError) {
  // lambda on |dFr/dt| over [0.1, 0.5] at 100 N/s: Y = 1/9 at rest and 8/9 at or beyond the scale
  // (uniform partitions), whatever the force error; the other tuners keep the paper's inputs.
  SmfcConfig config;
  config.valve[0].lambda = {.input_scale = 100.0, .gain_min = 0.1, .gain_max = 0.5};
  config.valve[0].lambda.input = TunerInput::reference_rate;
  config.valve[1].lambda = config.valve[0].lambda;
  SmfcController c(config);
  const double at_rest = 0.1 + 0.4 / 9.0, moving = 0.1 + 0.4 * 8.0 / 9.0;
  Reference r;
  r.f = 150.0;
  r.has_derivatives = true;
  c.reset(at(0.0, 50.0), r);
  for (double f : {50.0, 150.0, 300.0}) {
    c.step(at(1e-3, f), r);
    EXPECT_NEAR(c.internals().lambda[0], at_rest, 1e-12) << f;
  }
  r.df = -400.0;
  c.step(at(2e-3, 150.0), r);
  EXPECT_NEAR(c.internals().lambda[0], moving, 1e-12);
  EXPECT_EQ(c.internals().lambda[1], c.internals().lambda[0]);
  // A reference without derivatives (a table): the rate is its difference over the period.
  Reference table;
  table.f = 150.0;
  c.reset(at(0.0, 150.0), table);
  table.f = 150.05;  // 50 N/s
  c.step(at(1e-3, 150.0), table);
  EXPECT_NEAR(c.internals().lambda[0], 0.1 + 0.4 * c.lambda_tuner(0).engine().evaluate(0.5), 1e-9);
  table.f = 150.05;
  c.step(at(2e-3, 150.0), table);
  EXPECT_NEAR(c.internals().lambda[0], at_rest, 1e-12);
}

// An SMFC with equivalent control and active damping, for the rate schedule's tests.
SmfcConfig damped_smfc(double eps, double damping_per_s) {
  SmfcConfig c;
  c.eps = eps;
  c.equivalent.enabled = true;
  c.equivalent.damping_per_s = damping_per_s;
  return c;
}

// The periods k >= from in which a and b, fed the same measurements and references, command the
// same to the bit (-1: all of them did).
int first_difference(SmfcController& a, SmfcController& b, const std::function<Reference(double)>& reference,
                     int periods, int from) {
  Measurement m = at(0.0, 60.0);
  m.p1 = 3.0e5;
  m.p2 = 2.0e5;
  a.reset(m, reference(0.0));
  b.reset(m, reference(0.0));
  for (int k = 1; k <= periods; ++k) {
    const double t = 1e-3 * k;
    m = at(t, 60.0 + 40.0 * std::sin(3.0 * t) + 5.0 * std::sin(97.0 * t));
    m.p1 = 3.0e5 + 1.0e4 * std::sin(5.0 * t);
    m.p2 = 2.0e5 - 1.0e4 * std::sin(7.0 * t);
    const Reference r = reference(t);
    const Command ua = a.step(m, r), ub = b.step(m, r);
    if (k >= from && (ua.u1 != ub.u1 || ua.u2 != ub.u2)) return k;
  }
  return -1;
}

TEST(Smfc, ARateScheduleWithEqualValuesIsTheControllerWithout) {
  SmfcConfig scheduled = damped_smfc(20.0, 12.0);
  scheduled.rate_schedule = {.enabled = true,
                             .eps_at_rest = 20.0,
                             .eps_in_motion = 20.0,
                             .damping_at_rest_per_s = 12.0,
                             .damping_in_motion_per_s = 12.0};
  SmfcController a(damped_smfc(20.0, 12.0)), b(scheduled);
  EXPECT_EQ(first_difference(a, b, ref, 3000, 1), -1);
  // With no damping at all the schedule still runs the damping's path, at a gain of 0.
  scheduled.rate_schedule.damping_at_rest_per_s = scheduled.rate_schedule.damping_in_motion_per_s = 0.0;
  SmfcController c(damped_smfc(20.0, 0.0)), d(scheduled);
  EXPECT_EQ(first_difference(c, d, ref, 3000, 1), -1);
}

TEST(Smfc, ARateScheduleHoldsItsRestValuesAtRestAndItsMotionValuesInMotion) {
  SmfcConfig scheduled = damped_smfc(50.0, 0.0);
  scheduled.rate_schedule = {.enabled = true,
                             .scale_nps = 100.0,
                             .filter_s = 0.01,
                             .eps_at_rest = 30.0,
                             .eps_in_motion = 4.0,
                             .damping_at_rest_per_s = 2.0,
                             .damping_in_motion_per_s = 40.0};
  const auto hold = [](double) {
    Reference r;
    r.f = 100.0;
    r.has_derivatives = true;
    return r;
  };
  // A ramp at ten times the scale: the filtered rate passes the scale after 0.01 ln(10/9) s.
  const auto ramp = [](double t) {
    Reference r;
    r.f = 100.0 + 1000.0 * t;
    r.df = 1000.0;
    r.has_derivatives = true;
    return r;
  };
  SmfcController rest(damped_smfc(30.0, 2.0)), motion(damped_smfc(4.0, 40.0));
  SmfcController a(scheduled), b(scheduled);
  EXPECT_EQ(first_difference(rest, a, hold, 1000, 1), -1);
  EXPECT_EQ(first_difference(motion, b, ramp, 1000, 3), -1);
  // And in between it is neither: over the hold the motion values command otherwise.
  SmfcController c(scheduled);
  EXPECT_EQ(first_difference(motion, c, hold, 1000, 1), 1);
}

TEST(Smc, RelayIsSignWithoutBoundaryLayerAndBetaFixedIsUsed) {
  EXPECT_EQ(relay(3.0, 0.0), 1.0);
  EXPECT_EQ(relay(-1e-9, 0.0), -1.0);
  EXPECT_EQ(relay(0.0, 0.0), 0.0);
  EXPECT_EQ(relay(5.0, 10.0), 0.5);
  EXPECT_EQ(relay(-50.0, 10.0), -1.0);
  ValveGains g{0.1, 0.01, 0.0, 0.0, 0.2};
  BetaConfig fixed;
  fixed.mode = BetaMode::fixed;
  fixed.value1 = -0.03;
  fixed.value2 = -0.002;
  apply_beta(fixed, g);
  // s > 0, IdF < 0, dF > 0: phi1 = beta1, phi2 = alpha2.
  EXPECT_DOUBLE_EQ(sliding_law(g, -2.0, 4.0, 1.0, 0.0), -0.03 * -2.0 + 0.01 * 4.0 + 0.2);
  BetaConfig mirror;  // ratio -1: phi*x = alpha*|x|*sgn(s)
  apply_beta(mirror, g);
  EXPECT_DOUBLE_EQ(sliding_law(g, -2.0, 4.0, 1.0, 0.0), 0.1 * 2.0 + 0.01 * 4.0 + 0.2);
  EXPECT_DOUBLE_EQ(sliding_law(g, -2.0, 4.0, -1.0, 0.0), -(0.1 * 2.0 + 0.01 * 4.0 + 0.2));
}

TEST(Controllers, StepsAllocateNothingAndAreDeterministic) {
  SmfcConfig separate;
  separate.share_valve_tuners = false;
  separate.friction.enabled = true;
  SmcConfig smc;
  smc.friction.enabled = true;
  smc.friction.velocity_source = VelocitySource::position;
  SmfcConfig scheduled = damped_smfc(20.0, 0.0);
  scheduled.rate_schedule = {
      .enabled = true, .eps_at_rest = 30.0, .eps_in_motion = 5.0, .damping_in_motion_per_s = 30.0};
  for (const auto& c :
       {make_controller(builtin_controller_config("pi")), make_controller(builtin_controller_config("smc")),
        make_controller(builtin_controller_config("smfc")), make_smfc(separate), make_smc(smc), make_smfc(scheduled)}) {
    auto twin = c->clone();
    std::vector<Command> first;
    first.reserve(3000);
    {
      testing::AllocationScope scope;
      drive(*c, 3000, [&](const Command& u) { first.push_back(u); });
      EXPECT_EQ(scope.allocations(), 0u) << c->kind();
    }
    std::size_t k = 0;
    drive(*twin, 3000, [&](const Command& u) {
      EXPECT_EQ(u.u1, first[k].u1);
      EXPECT_EQ(u.u2, first[k].u2);
      ++k;
    });
    std::size_t again = 0;  // reset() starts the same run over
    drive(*c, 3000, [&](const Command& u) { EXPECT_EQ(u.u1, first[again++].u1); });
  }
}

// A force plant with the rig's structure, F' = b*(u1 - u2)/2 through a first-order valve lag:
// with the documented signs the SMFC holds the force on a step reference; with the valves
// swapped (the opposite sign convention) the loop runs away.
double closed_loop_error(Controller& c, bool swap_valves) {
  const double b = 8.0e3, dt = 1e-3, lag = 3e-3;
  double f = 50.0, v1 = 0.0, v2 = 0.0;
  Reference r;
  r.f = 120.0;
  c.reset(at(0.0, f), r);
  double worst_late = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    Command u = c.step(at(k * dt, f), r);
    if (swap_valves) std::swap(u.u1, u.u2);
    v1 += dt / lag * (u.u1 - v1);
    v2 += dt / lag * (u.u2 - v2);
    f += dt * b * 0.5 * (v1 - v2);
    f = std::max(-500.0, std::min(500.0, f));
    if (k > 2000) worst_late = std::max(worst_late, std::fabs(r.f - f));
  }
  return worst_late;
}

TEST(Smfc, DocumentedSignsStabiliseAndTheOppositeDoesNot) {
  SmfcController good(SmfcConfig{});
  EXPECT_LT(closed_loop_error(good, false), 2.0);
  SmfcController bad(SmfcConfig{});
  EXPECT_GT(closed_loop_error(bad, true), 100.0);
  SmcController smc(SmcConfig{});
  EXPECT_LT(closed_loop_error(smc, false), 2.0);
}

TEST(FrictionCompensation, PulsesAddUpToThePredictedFrictionChange) {
  FrictionCompensationConfig f;
  f.enabled = true;
  FrictionCompensator comp(f, 1e-3);
  Reference r0;
  r0.has_derivatives = true;
  comp.reset(Measurement{}, r0);
  double total = 0.0;
  for (int k = 1; k <= 500; ++k) {
    const Reference r = ref(k * 1e-3);
    total += comp.step(Measurement{}, r);
  }
  // The pulses telescope: their sum times b*T is Ff(v_end) - Ff(0) = Ff(v_end).
  const double v_end = ref(0.5).df / f.stiffness_npm;
  EXPECT_NEAR(total * f.force_rate_per_command_nps * 1e-3, predicted_friction_n(f, v_end), 1e-9);
  EXPECT_NEAR(predicted_friction_n(f, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(predicted_friction_n(f, 1.0), f.coulomb_n + f.viscous_nspm, 1e-9);  // Stribeck decayed
  EXPECT_NEAR(predicted_friction_n(f, -0.002), -predicted_friction_n(f, 0.002), 1e-15);
  f.enabled = false;
  FrictionCompensator off(f, 1e-3);
  off.reset(Measurement{}, r0);
  EXPECT_EQ(off.step(Measurement{}, ref(0.1)), 0.0);
}

TEST(Controllers, ConstructorsRefuseInvalidConfigurations) {
  SmfcConfig c;
  c.valve[0].alpha2.in_b1 = 0.8;
  EXPECT_THROW(SmfcController{c}, InputError);
  SmcConfig s;
  s.lambda = -1.0;
  try {
    SmcController{s};
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("smc.lambda"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pneuforce::controller
