// Property: a controller built from any valid configuration (PI, SMC, SMFC from random in-range
// values) never commands a valve outside [-1, 1] and never commands NaN, whatever it measures.
// The measurement sequences include dropped samples (NaN), saturated converters (+/-inf) and
// absurd finite values: a controller on a rig sees those when a sensor or cable fails, and the
// supervisor trips one period later at the earliest, so the command of that period must
// still be a number the D/A can take (docs/reliability.md, "Non-finite measurements").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/smfc.hpp"
#include "property_random.hpp"

namespace pneuforce::property {
namespace {

using controller::BetaConfig;
using controller::BetaMode;
using controller::ControllerConfig;
using controller::ControllerKind;
using controller::FuzzySystemConfig;

FuzzySystemConfig random_fuzzy(Draw& draw, double scale, double gain_top) {
  FuzzySystemConfig f;
  f.input_scale = draw.log_uniform(1e-2 * scale, 1e2 * scale);
  f.in_b1 = draw.uniform(0.01, 0.98);
  f.in_b2 = draw.uniform(f.in_b1 + 0.005, 0.995);
  f.out_b1 = draw.uniform(0.01, 0.98);
  f.out_b2 = draw.uniform(f.out_b1 + 0.005, 0.995);
  f.gain_min = draw.chance(0.3) ? 0.0 : draw.uniform(0.0, gain_top);
  f.gain_max = f.gain_min + draw.uniform(0.0, gain_top);
  return f;
}

BetaConfig random_beta(Draw& draw, double alpha1_top, double alpha2_top) {
  BetaConfig b;
  if (draw.chance(0.5)) {
    b.mode = BetaMode::ratio;
    b.ratio1 = draw.uniform(-1.0, 1.0);
    b.ratio2 = draw.uniform(-1.0, 1.0);
  } else {
    b.mode = BetaMode::fixed;
    b.value1 = -draw.uniform(0.0, alpha1_top);
    b.value2 = -draw.uniform(0.0, alpha2_top);
  }
  return b;
}

controller::FrictionCompensationConfig random_friction(Draw& draw) {
  controller::FrictionCompensationConfig f;
  f.enabled = draw.chance(0.5);
  f.coulomb_n = draw.uniform(0.0, 100.0);
  f.static_n = draw.uniform(0.0, 150.0);
  f.stribeck_mps = draw.log_uniform(1e-4, 0.2);
  f.smoothing_mps = draw.log_uniform(1e-5, 0.05);
  f.viscous_nspm = draw.uniform(0.0, 500.0);
  f.stiffness_npm = draw.log_uniform(1e2, 1e7);
  f.force_rate_per_command_nps = draw.log_uniform(1e2, 1e6);
  f.gain = draw.uniform(0.0, 2.0);
  f.velocity_source = draw.chance(0.5) ? controller::VelocitySource::reference : controller::VelocitySource::position;
  f.velocity_filter_hz = draw.log_uniform(0.1, 500.0);
  return f;
}

ControllerConfig random_config(Draw& draw) {
  ControllerConfig c;
  const double period_s = draw.log_uniform(1e-4, 1e-2), filter_hz = draw.log_uniform(0.5, 1000.0);
  switch (draw.integer(0, 2)) {
    case 0:
      c.kind = ControllerKind::pi;
      c.pi = controller::PiConfig{};
      c.pi.kp = draw.uniform(0.0, 0.05);
      c.pi.ki = draw.uniform(0.0, 1.0);
      c.pi.filter_hz = filter_hz;
      c.pi.period_s = period_s;
      break;
    case 1:
      c.kind = ControllerKind::smc;
      c.smc.c1 = draw.uniform(0.0, 200.0);
      c.smc.alpha1 = draw.uniform(0.0, 0.5);
      c.smc.alpha2 = draw.uniform(0.0, 0.01);
      c.smc.beta = random_beta(draw, 0.5, 0.01);
      c.smc.lambda = draw.uniform(0.0, 2.0);
      c.smc.eps = draw.chance(0.2) ? 0.0 : draw.log_uniform(1e-3, 1e3);
      c.smc.filter_hz = filter_hz;
      c.smc.period_s = period_s;
      c.smc.friction = random_friction(draw);
      break;
    default:
      c.kind = ControllerKind::smfc;
      c.smfc.c1 = random_fuzzy(draw, 5.0, 100.0);
      c.smfc.share_valve_tuners = draw.chance(0.5);
      for (auto& v : c.smfc.valve) {
        v.alpha1 = random_fuzzy(draw, 5.0, 0.5);
        v.alpha2 = random_fuzzy(draw, 10.0, 0.01);
        v.lambda = random_fuzzy(draw, 150.0, 2.0);
        v.beta = random_beta(draw, 0.5, 0.01);
      }
      c.smfc.eps = draw.chance(0.2) ? 0.0 : draw.log_uniform(1e-3, 1e3);
      c.smfc.filter_hz = filter_hz;
      c.smfc.period_s = period_s;
      c.smfc.friction = random_friction(draw);
      break;
  }
  return c;
}

// A force measurement: mostly plausible, sometimes absurd, sometimes not a number at all.
double random_force(Draw& draw, double previous, bool faults) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (faults) {
    switch (draw.integer(0, 39)) {
      case 0:
        return std::numeric_limits<double>::quiet_NaN();
      case 1:
        return kInf;
      case 2:
        return -kInf;
      case 3:
        return draw.chance(0.5) ? 1e300 : -1e300;
      case 4:
        return std::numeric_limits<double>::denorm_min();
      default:
        break;
    }
  }
  return previous + draw.normal() * 20.0;
}

controller::Measurement random_measurement(Draw& draw, double t, double f, bool faults) {
  controller::Measurement m{t, f, draw.uniform(1e5, 6e5), draw.uniform(1e5, 6e5), draw.uniform(0.0, 0.1)};
  if (faults && draw.chance(0.02)) m.x = std::numeric_limits<double>::quiet_NaN();
  if (faults && draw.chance(0.02)) m.p1 = std::numeric_limits<double>::infinity();
  return m;
}

controller::Reference random_reference(Draw& draw, double t) {
  controller::Reference r;
  r.f = 150.0 - 100.0 * std::cos(t * draw.uniform(0.5, 1.5)) + draw.normal() * 5.0;
  r.has_derivatives = draw.chance(0.5);
  r.df = r.has_derivatives ? draw.normal() * 300.0 : 0.0;
  r.ddf = r.has_derivatives ? draw.normal() * 1000.0 : 0.0;
  return r;
}

void run_cases(int cases, int steps, bool faults, std::uint64_t seed) {
  Draw draw(seed);
  for (int c = 0; c < cases; ++c) {
    const ControllerConfig config = random_config(draw);
    std::string why;
    ASSERT_TRUE(config.IsValid(&why)) << "case " << c << " (" << controller::kind_name(config.kind) << "): " << why;
    const std::unique_ptr<controller::Controller> ctl = controller::make_controller(config);
    double f = draw.uniform(0.0, 300.0), t = 0.0;
    ctl->reset(random_measurement(draw, t, f, false), random_reference(draw, t));
    for (int k = 0; k < steps; ++k) {
      t += config.kind == ControllerKind::pi ? config.pi.period_s : ctl->period_s();
      const double measured = random_force(draw, f, faults);
      if (std::isfinite(measured) && std::fabs(measured) < 1e4) f = measured;
      const controller::Command u = ctl->step(random_measurement(draw, t, measured, faults), random_reference(draw, t));
      ASSERT_FALSE(std::isnan(u.u1) || std::isnan(u.u2))
          << "case " << c << " (" << controller::kind_name(config.kind) << ") step " << k << " measured " << measured;
      ASSERT_TRUE(u.u1 >= -1.0 && u.u1 <= 1.0 && u.u2 >= -1.0 && u.u2 <= 1.0)
          << "case " << c << " (" << controller::kind_name(config.kind) << ") step " << k << ": u1 " << u.u1 << " u2 "
          << u.u2;
    }
  }
}

TEST(ControllerProperty, RandomValidConfigurationsCommandInsideTheRangeOnPlausibleMeasurements) {
  run_cases(1500, 400, false, kPropertySeed + 4);
}

TEST(ControllerProperty, NonFiniteAndAbsurdMeasurementsNeverGiveANaNOrOutOfRangeCommand) {
  run_cases(1500, 400, true, kPropertySeed + 5);
}

}  // namespace
}  // namespace pneuforce::property
