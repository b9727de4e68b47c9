// The equivalent control: the inverse flow law and deadband inverse against the forward law of
// plant::Model, the Taylor preview, and in closed loop on the simulated rig (plant::SimulatedRig,
// noise and converters on) the 2 Hz sine it exists for; allocation-free steps.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/equivalent_control.hpp"
#include "pneuforce/controller/pi.hpp"
#include "pneuforce/controller/sliding_mode.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::controller {
namespace {

using plant::ParamId;
constexpr double kPi = 3.14159265358979323846;

double relative(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

// 150 - 100 cos(2 pi f t), the reference cases' sine, with its three derivatives.
Reference sine_reference(double t, double hz) {
  const double w = 2.0 * kPi * hz;
  Reference r;
  r.f = 150.0 - 100.0 * std::cos(w * t);
  r.df = 100.0 * w * std::sin(w * t);
  r.ddf = 100.0 * w * w * std::cos(w * t);
  r.dddf = -100.0 * w * w * w * std::sin(w * t);
  r.has_derivatives = true;
  return r;
}

struct LoopResult {
  double rmse_n = 0.0, iae_ns = 0.0;
  std::vector<double> error_n;  // reference minus true contact force, each period
};

// Centred moving average over 2 h + 1 samples (shorter at the ends).
std::vector<double> moving_average(const std::vector<double>& x, int h) {
  std::vector<double> sum(x.size() + 1, 0.0), out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) sum[i + 1] = sum[i] + x[i];
  const auto n = static_cast<long long>(x.size());
  for (long long i = 0; i < n; ++i) {
    const long long lo = std::max(0LL, i - h), hi = std::min(n, i + h + 1);
    out[static_cast<std::size_t>(i)] =
        (sum[static_cast<std::size_t>(hi)] - sum[static_cast<std::size_t>(lo)]) / static_cast<double>(hi - lo);
  }
  return out;
}

// RMS of the error between about 5 and 25 Hz (a 21-sample average minus a 101-sample one at
// 1 kHz), after the first second: where the payload's resonance on the contact spring shows.
double resonance_band_rms(const std::vector<double>& e) {
  const std::vector<double> fast = moving_average(e, 10), slow = moving_average(e, 50);
  double sum = 0.0;
  for (std::size_t k = 1000; k < e.size(); ++k) sum += (fast[k] - slow[k]) * (fast[k] - slow[k]);
  return std::sqrt(sum / static_cast<double>(e.size() - 1000));
}

// The controller on the simulated rig (noise, 12-bit converters, deadband 0.02, lag 3 ms) for
// `duration_s` of the sine, measured like sim::run_closed_loop: true contact force at the start
// of each period against the reference.
LoopResult run_sine(Controller& c, double hz, double duration_s, double payload_kg = 0.0) {
  plant::Params truth = plant::simulated_rig_params();
  truth[ParamId::payload_kg] = payload_kg;
  plant::SimulatedRigOptions options;
  options.period_s = c.period_s();
  plant::SimulatedRig rig(truth, options);
  rig.reset_to_contact(50.0);
  const double dt = c.period_s();
  const long long periods = std::llround(duration_s / dt);
  plant::RigSample m = rig.read();
  c.reset(Measurement{m.t, m.f, m.p1, m.p2, m.x}, sine_reference(0.0, hz));
  double sum_sq = 0.0, sum_abs = 0.0;
  std::vector<double> error;
  error.reserve(static_cast<std::size_t>(periods));
  for (long long k = 0; k < periods; ++k) {
    if (k > 0) m = rig.read();
    const Reference r = sine_reference(m.t, hz);
    const Command u = c.step(Measurement{m.t, m.f, m.p1, m.p2, m.x}, r);
    const double e = r.f - rig.true_contact_force();
    sum_sq += e * e;
    sum_abs += std::fabs(e);
    error.push_back(e);
    double a1, a2;
    rig.write_and_advance(u.u1, u.u2, &a1, &a2);
  }
  return {std::sqrt(sum_sq / static_cast<double>(periods)), sum_abs * dt, std::move(error)};
}

EquivalentControlConfig enabled_equivalent() {
  EquivalentControlConfig e;
  e.enabled = true;
  return e;
}

const plant::Model<double>& rig_model() {
  static const plant::Model<double> model(plant::simulated_rig_params());
  return model;
}

// Pressures (Pa abs) spanning the fill branches at ps = 6e5, b = 0.3: choked r = p/ps <= 0.3,
// subsonic up to 0.999, laminar above; and the exhaust branches at pa = 101325: choked
// p >= pa/b = 3.38e5, subsonic down to pa/0.999, laminar below.
const std::vector<double>& fill_pressures() {
  static const std::vector<double> p = {1.2e5, 1.5e5, 1.79e5, 1.81e5, 2.5e5, 3.5e5, 4.5e5, 5.5e5, 5.99e5, 5.9995e5};
  return p;
}
const std::vector<double>& exhaust_pressures() {
  static const std::vector<double> p = {1.0135e5, 1.02e5, 1.1e5, 1.6e5, 2.4e5, 3.37e5, 3.39e5, 4.5e5, 5.99e5};
  return p;
}

TEST(InverseFlowLaw, RoundTripsTheForwardLawWhenFilling) {
  const plant::Model<double>& m = rig_model();
  const double cf = m.p[ParamId::c_fill1], ce = m.p[ParamId::c_exh1];
  int choked = 0, subsonic = 0, laminar = 0;
  for (double p : fill_pressures()) {
    const double r = p / m.p[ParamId::supply_pa];
    choked += r <= 0.3;
    subsonic += r > 0.3 && r <= plant::kLaminarRatio;
    laminar += r > plant::kLaminarRatio;
    for (double xi : {1e-4, 0.013, 0.25, 0.5, 0.999, 1.0}) {
      double fill = 0.0;
      const double mdot = m.chamber_mass_flow(p, xi, cf, ce, &fill);
      ASSERT_GT(mdot, 0.0);
      const double back = spool_for_mass_flow(m, mdot, p, cf, ce);
      EXPECT_LE(relative(back, xi), 1e-9) << "p " << p << " xi " << xi;
      // and the flow it gives is the flow asked for
      EXPECT_LE(relative(m.chamber_mass_flow(p, back, cf, ce, &fill), mdot), 1e-9) << p;
    }
  }
  EXPECT_GE(choked, 2);
  EXPECT_GE(subsonic, 5);
  EXPECT_GE(laminar, 1);
}

TEST(InverseFlowLaw, RoundTripsTheForwardLawWhenExhausting) {
  const plant::Model<double>& m = rig_model();
  const double cf = m.p[ParamId::c_fill2], ce = m.p[ParamId::c_exh2];
  int choked = 0, subsonic = 0;
  for (double p : exhaust_pressures()) {
    const double r = m.p[ParamId::ambient_pa] / p;
    choked += r <= 0.3;
    subsonic += r > 0.3 && r <= plant::kLaminarRatio;
    for (double xi : {-1e-4, -0.013, -0.25, -0.5, -1.0}) {
      double fill = 0.0;
      const double mdot = m.chamber_mass_flow(p, xi, cf, ce, &fill);
      ASSERT_LT(mdot, 0.0);
      EXPECT_EQ(fill, 0.0);
      const double back = spool_for_mass_flow(m, mdot, p, cf, ce);
      EXPECT_LE(relative(back, xi), 1e-9) << "p " << p << " xi " << xi;
      EXPECT_LE(relative(m.chamber_mass_flow(p, back, cf, ce, &fill), mdot), 1e-9) << p;
    }
  }
  EXPECT_GE(choked, 3);
  EXPECT_GE(subsonic, 4);
}

TEST(InverseFlowLaw, SaturatesAndRefusesTheImpossibleDirection) {
  const plant::Model<double>& m = rig_model();
  const double cf = 1.2e-8, ce = 1.5e-8, ps = 6e5, pa = 101325.0;
  double fill = 0.0;
  const double full = m.chamber_mass_flow(3e5, 1.0, cf, ce, &fill);
  EXPECT_EQ(spool_for_mass_flow(m, 2.0 * full, 3e5, cf, ce), 1.0);
  EXPECT_EQ(spool_for_mass_flow(m, -10.0 * full, 3e5, cf, ce), -1.0);
  EXPECT_EQ(spool_for_mass_flow(m, 0.0, 3e5, cf, ce), 0.0);
  EXPECT_EQ(spool_for_mass_flow(m, std::nan(""), 3e5, cf, ce), 0.0);
  EXPECT_EQ(spool_for_mass_flow(m, 1e-4, ps + 1.0, cf, ce), 0.0);   // filling would empty it
  EXPECT_EQ(spool_for_mass_flow(m, -1e-4, pa - 1.0, cf, ce), 0.0);  // exhausting would fill it
  EXPECT_EQ(spool_for_mass_flow(m, 1e-4, ps, cf, ce), 1.0);         // out of reach: open fully
}

TEST(DeadbandInverse, IsUndoneByThePlantsDeadband) {
  for (double d : {0.0, 0.02, 0.1, 0.5}) {
    plant::Params p = plant::simulated_rig_params();
    p[ParamId::valve_deadband] = d;
    const plant::Model<double> m(p);
    for (double xi = -1.0; xi <= 1.0; xi += 1.0 / 64.0) {
      const double u = deadband_inverse(xi, d);
      EXPECT_LE(std::fabs(u), 1.0);
      EXPECT_NEAR(m.deadband(u), xi, 1e-14) << d << " " << xi;
      if (xi != 0.0) {
        EXPECT_GE(std::fabs(u), d);
      }
    }
  }
  EXPECT_EQ(deadband_inverse(0.0, 0.02), 0.0);
  EXPECT_EQ(deadband_inverse(std::nan(""), 0.02), 0.0);
  EXPECT_EQ(deadband_inverse(1e-12, 0.02), 0.02 + 0.98e-12);
  EXPECT_EQ(deadband_inverse(-3.0, 0.02), -1.0);
}

// In a hold the feedforward asks for no flow (xi = 0). With the deadband inverse on the
// feedforward alone a feedback command smaller than the deadband leaves the valve closed; on the
// total command it opens the valve by that much, and where the feedforward already opens it the
// two modes agree.
TEST(DeadbandInverse, OnTheTotalCommandAFeedbackSmallerThanTheDeadbandOpensTheValve) {
  const plant::Model<double>& m = rig_model();
  const double d = plant::simulated_rig_params()[ParamId::valve_deadband];
  ASSERT_GT(d, 0.01);
  const plant::State<double> s = plant::initial_state(m, 150.0);
  const Measurement at_rest{0.0, 150.0, s.p1, s.p2, s.x};
  Reference hold;
  hold.f = 150.0;
  hold.has_derivatives = true;
  EquivalentControlConfig cfg = enabled_equivalent();
  EquivalentControl on_feedforward(cfg, 100.0, 1e-3);
  cfg.deadband_inverse = DeadbandInverse::total;
  EquivalentControl on_total(cfg, 100.0, 1e-3);
  for (EquivalentControl* e : {&on_feedforward, &on_total}) e->reset(at_rest, hold);
  const Command eq_a = on_feedforward.step(at_rest, hold), eq_b = on_total.step(at_rest, hold);
  ASSERT_EQ(on_total.terms().xi1, 0.0);
  const double fb = 0.5 * d;
  const Command a = on_feedforward.combine(eq_a, fb, -fb), b = on_total.combine(eq_b, fb, -fb);
  EXPECT_EQ(m.deadband(a.u1), 0.0);  // eaten by the deadband
  EXPECT_EQ(m.deadband(a.u2), 0.0);
  EXPECT_NEAR(m.deadband(b.u1), fb, 1e-15);  // reaches the spool
  EXPECT_NEAR(m.deadband(b.u2), -fb, 1e-15);
  // A rising reference: the feedforward opens the valve beyond the deadband, and the feedback adds
  // to the opening in both modes alike (to the deadband's slope, 1 - d).
  const Reference rise = sine_reference(0.1, 2.0);
  const Command ra = on_feedforward.step(at_rest, rise), rb = on_total.step(at_rest, rise);
  ASSERT_GT(std::fabs(on_total.terms().xi1), 0.05);
  const double fb2 = 0.01;
  EXPECT_NEAR(m.deadband(on_total.combine(rb, fb2, fb2).u1), m.deadband(on_feedforward.combine(ra, fb2, fb2).u1),
              fb2 * d / (1.0 - d) + 1e-12);
  // Disabled, the feedback alone is the command in either mode.
  EquivalentControl off;
  EXPECT_EQ(off.combine(Command{}, fb, -fb).u1, fb);
  EXPECT_EQ(off.combine(Command{}, 3.0, -3.0).u2, -1.0);
}

// The active damping's opening flips sign with the sensor noise in a hold. On the total command
// the feedback goes through the deadband inverse, but the damping must still join after it: a
// damping opening smaller than the deadband stays in the deadband instead of opening the valve
// by the whole deadband each period.
TEST(DeadbandInverse, OnTheTotalCommandTheDampingStillJoinsAfterTheInverse) {
  const plant::Model<double>& m = rig_model();
  const double d = plant::simulated_rig_params()[ParamId::valve_deadband];
  const plant::State<double> s = plant::initial_state(m, 150.0);
  Reference hold;
  hold.f = 150.0;
  hold.has_derivatives = true;
  EquivalentControlConfig cfg = enabled_equivalent();
  cfg.deadband_inverse = DeadbandInverse::total;
  cfg.damping_per_s = 20.0;
  EquivalentControl e(cfg, 100.0, 1e-3);
  e.reset(Measurement{0.0, 150.0, s.p1, s.p2, s.x}, hold);
  // The force sensor reads 2 N above the pressures' balance: a net force error, a damping opening.
  const Measurement m1{1e-3, 152.0, s.p1, s.p2, s.x};
  const Command eq = e.step(m1, hold);
  const EquivalentControlTerms& t = e.terms();
  ASSERT_NE(t.damping_xi1, 0.0);
  ASSERT_LT(std::fabs(t.damping_xi1), d);
  ASSERT_NEAR(t.xi1 - t.damping_xi1, 0.0, 1e-15);  // the feedforward asks for no flow
  const Command no_fb = e.combine(eq, 0.0, 0.0);
  EXPECT_NEAR(no_fb.u1, t.damping_xi1, 1e-15);
  EXPECT_EQ(m.deadband(no_fb.u1), 0.0);  // eaten by the deadband, as in `equivalent`
  EXPECT_NEAR(no_fb.u2, t.damping_xi2, 1e-15);
  // The feedback is inverted on its own and the damping added: fb reaches the spool.
  const double fb = 0.5 * d;
  const Command with_fb = e.combine(eq, fb, -fb);
  EXPECT_NEAR(with_fb.u1, deadband_inverse(fb, d) + t.damping_xi1, 1e-15);
  EXPECT_NEAR(with_fb.u2, deadband_inverse(-fb, d) + t.damping_xi2, 1e-15);
}

TEST(Preview, TaylorOfASineMatchesTheSineAhead) {
  // The default horizon at 50 Hz filtering: lag 3 ms + 1/(2 pi 50) = 6.18 ms, plus 5 ms extra.
  const double w = 2.0 * kPi * 2.0;
  for (double h : {0.00618, 0.01118}) {
    // Lagrange remainders of the third-order expansion: A (w h)^4/24 for f, A w (w h)^3/6 for
    // df, A w^2 (w h)^2/2 for ddf.
    const double tol_f = 100.0 * std::pow(w * h, 4) / 24.0;
    const double tol_df = 100.0 * w * std::pow(w * h, 3) / 6.0;
    const double tol_ddf = 100.0 * w * w * std::pow(w * h, 2) / 2.0;
    double worst_f = 0.0, unpreviewed = 0.0;
    for (double t = 0.0; t < 0.5; t += 0.0013) {
      const Reference now = sine_reference(t, 2.0), ahead = sine_reference(t + h, 2.0);
      const PreviewedReference p = preview_reference(now.f, now.df, now.ddf, now.dddf, h);
      EXPECT_LE(std::fabs(p.f - ahead.f), tol_f * (1 + 1e-9)) << t;
      EXPECT_LE(std::fabs(p.df - ahead.df), tol_df * (1 + 1e-9)) << t;
      EXPECT_LE(std::fabs(p.ddf - ahead.ddf), tol_ddf * (1 + 1e-9)) << t;
      EXPECT_EQ(p.dddf, now.dddf);
      worst_f = std::max(worst_f, std::fabs(p.f - ahead.f));
      unpreviewed = std::max(unpreviewed, std::fabs(now.f - ahead.f));
    }
    EXPECT_LT(worst_f, 2e-3);     // N, against 100 N of amplitude
    EXPECT_GT(unpreviewed, 5.0);  // what the preview removes
  }
  // The controller's horizon is the valve lag plus the filter's lag plus the extra preview.
  EquivalentControlConfig e = enabled_equivalent();
  e.preview_s = 0.002;
  const EquivalentControl ec(e, 50.0, 1e-3);
  EXPECT_NEAR(ec.horizon_s(), 0.003 + 1.0 / (2.0 * kPi * 50.0) + 0.002, 1e-15);
}

// Quasi-static contact (no inertia, no friction): a rising reference fills chamber 1 and
// exhausts chamber 2 with the flows of the chamber equations.
TEST(EquivalentControl, RisingForceFillsChamberOneAndExhaustsChamberTwo) {
  EquivalentControlConfig e = enabled_equivalent();
  e.friction_share = 0.0;
  EquivalentControl ec(e, 50.0, 1e-3);
  const plant::Model<double>& m = ec.model();
  const plant::State<double> s = plant::initial_state(m, 100.0);
  const Measurement meas{0.0, 100.0, s.p1, s.p2, s.x};
  Reference r;
  r.f = 100.0;
  r.df = 500.0;
  r.has_derivatives = true;
  ec.reset(meas, r);
  const Command u = ec.step(meas, r);
  const EquivalentControlTerms& t = ec.terms();
  EXPECT_GT(u.u1, m.p[ParamId::valve_deadband]);
  EXPECT_LT(u.u2, -m.p[ParamId::valve_deadband]);
  const double v = 500.0 / m.p[ParamId::stiffness_npm];
  EXPECT_NEAR(t.velocity_mps, v, 1e-15);
  EXPECT_NEAR(t.pressure_force_rate_nps, 500.0 + m.p[ParamId::viscous_nspm] * 0.0, 1e-9);
  // The pressure rates the flows give through the model's own chamber equations.
  plant::State<double> moving = s;
  moving.v = v;
  moving.xi1 = t.xi1;
  moving.xi2 = t.xi2;
  const plant::Derivative<double> d = m.rates(moving, t.xi1, t.xi2, nullptr);
  EXPECT_NEAR(d.d.p1, t.dp1_paps, 1e-6 * std::fabs(t.dp1_paps));
  EXPECT_NEAR(d.d.p2, t.dp2_paps, 1e-6 * std::fabs(t.dp2_paps));
  EXPECT_NEAR(m.area1 * d.d.p1 - m.area2 * d.d.p2, 500.0, 1e-6 * 500.0);
  // Disabled: nothing.
  EquivalentControl off(EquivalentControlConfig{}, 50.0, 1e-3);
  off.reset(meas, r);
  const Command zero = off.step(meas, r);
  EXPECT_EQ(zero.u1, 0.0);
  EXPECT_EQ(zero.u2, 0.0);
}

TEST(EquivalentControl, RefusesAPlantWithoutAnInverseAtConfigure) {
  EquivalentControlConfig e = enabled_equivalent();
  e.plant[ParamId::c_exh2] = 0.0;
  std::string why;
  EXPECT_FALSE(e.IsValid(&why));
  EXPECT_EQ(why.substr(0, 14), "plant.c_exh2: ") << why;
  PiConfig pi;
  pi.equivalent = e;
  try {
    PiController c(pi);
    FAIL() << "accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("equivalent.plant.c_exh2"), std::string::npos) << error.what();
  }
  e = enabled_equivalent();
  e.plant[ParamId::rod_m] = 0.04;  // wider than the bore
  EXPECT_FALSE(e.IsValid(&why));
  EXPECT_EQ(why.substr(0, 12), "plant.rod_m:") << why;
  e = enabled_equivalent();
  e.gain = 2.0;
  EXPECT_FALSE(e.IsValid(&why));
  EXPECT_EQ(why.substr(0, 5), "gain:");
  e = enabled_equivalent();
  e.preview_s = -1e-3;
  EXPECT_FALSE(e.IsValid(&why));
  SmfcConfig smfc;
  smfc.equivalent.plant[ParamId::c_fill1] = 0.0;  // refused even when disabled
  EXPECT_THROW(SmfcController{smfc}, InputError);
}

TEST(EquivalentControl, GeometryOfAnotherCylinderIsNamed) {
  const plant::Params built = plant::simulated_rig_params();
  plant::Params rig = built;
  rig[ParamId::mass_kg] *= 1.3;  // identified parameters may differ: that is the feedback's job
  std::string why;
  EXPECT_TRUE(same_geometry(built, rig, &why)) << why;
  rig[ParamId::rod_m] = 0.016;
  EXPECT_FALSE(same_geometry(built, rig, &why));
  EXPECT_EQ(why.substr(0, 12), "plant.rod_m:") << why;
  rig = built;
  rig[ParamId::bore_m] *= 1.0 + 1e-9;  // rounding of a datasheet value: the same cylinder
  EXPECT_TRUE(same_geometry(built, rig, &why));
}

// The equivalent control exists for the fast sine, where a feedback-only loop is all phase lag.
TEST(EquivalentControl, AloneFollowsTheTwoHertzSineFarBetterThanFeedback) {
  PiController pi{PiConfig{}};
  const double pi_rmse = run_sine(pi, 2.0, 5.0).rmse_n;
  PiConfig only;
  only.kp = only.ki = 0.0;  // no feedback at all
  only.equivalent = enabled_equivalent();
  PiController feedforward(only);
  const double ff_rmse = run_sine(feedforward, 2.0, 5.0).rmse_n;
  PiConfig both;
  both.equivalent = enabled_equivalent();
  PiController pi_eq(both);
  const double both_rmse = run_sine(pi_eq, 2.0, 5.0).rmse_n;
  SmfcConfig smfc;
  smfc.equivalent = enabled_equivalent();
  SmfcController smfc_eq(smfc);
  const double smfc_rmse = run_sine(smfc_eq, 2.0, 5.0).rmse_n;
  std::printf("2 Hz sine RMSE: PI %.2f N, equivalent control alone %.2f N, PI + eq %.2f N, SMFC + eq %.2f N\n", pi_rmse,
              ff_rmse, both_rmse, smfc_rmse);
  EXPECT_GT(pi_rmse, 20.0);
  EXPECT_LT(ff_rmse, 10.0);
  EXPECT_LT(ff_rmse, 0.35 * pi_rmse);
  EXPECT_LT(both_rmse, 5.0);
  EXPECT_LT(smfc_rmse, 5.0);
  // Without the deadband inverse or the preview the feedforward is clearly worse.
  only.equivalent.deadband_share = 0.0;
  PiController no_deadband(only);
  EXPECT_GT(run_sine(no_deadband, 2.0, 5.0).rmse_n, 1.5 * ff_rmse);
}

// With a payload the piston is a lightly damped mass on the contact spring (11 Hz at 1.5 kg on
// the simulated rig) that friction keeps ringing; a feedforward cannot damp it. The active
// damping (net force fed back into the pressure force rate) must cut that ringing and, on a
// 1 Hz sine, the tracking error with it.
TEST(EquivalentControl, ActiveDampingDampsThePayloadResonance) {
  PiConfig plain;
  plain.equivalent = enabled_equivalent();
  PiConfig damped = plain;
  damped.equivalent.damping_per_s = 20.0;
  PiController without(plain), with(damped);
  const LoopResult a = run_sine(without, 1.0, 5.0, 1.5), b = run_sine(with, 1.0, 5.0, 1.5);
  const double ring_a = resonance_band_rms(a.error_n), ring_b = resonance_band_rms(b.error_n);
  std::printf("1 Hz sine at 1.5 kg: 5-25 Hz error %.2f -> %.2f N RMS, IAE %.1f -> %.1f N s\n", ring_a, ring_b, a.iae_ns,
              b.iae_ns);
  EXPECT_LT(ring_b, 0.7 * ring_a);
  EXPECT_LT(b.iae_ns, a.iae_ns);
  // Off, it is not there: damping_per_s = 0 gives the same commands whatever the washout.
  PiConfig off = plain;
  off.equivalent.damping_washout_hz = 3.0;
  PiController plain_again(plain), off_again(off);
  EXPECT_EQ(run_sine(plain_again, 1.0, 1.0, 1.5).error_n, run_sine(off_again, 1.0, 1.0, 1.5).error_n);
}

TEST(EquivalentControl, StepsAllocateNothingAndAreDeterministic) {
  PiConfig pi;
  pi.equivalent = enabled_equivalent();
  SmcConfig smc;
  smc.equivalent = enabled_equivalent();
  SmfcConfig smfc;
  smfc.equivalent = enabled_equivalent();
  smfc.share_valve_tuners = false;
  SmfcConfig smfc_total = smfc;
  smfc_total.equivalent.deadband_inverse = DeadbandInverse::total;
  smfc_total.equivalent.damping_per_s = 20.0;  // the active damping's path too
  const std::unique_ptr<Controller> controllers[] = {std::make_unique<PiController>(pi), make_smc(smc), make_smfc(smfc),
                                                     make_smfc(smfc_total)};
  for (const auto& c : controllers) {
    auto twin = c->clone();
    const plant::Model<double>& m = rig_model();
    std::vector<Command> first(2000);
    auto drive = [&](Controller& ctl, std::vector<Command>& out) {
      plant::State<double> s = plant::initial_state(m, 50.0);
      ctl.reset(Measurement{0.0, 50.0, s.p1, s.p2, s.x}, sine_reference(0.0, 2.0));
      for (int k = 1; k <= 2000; ++k) {
        const double t = k * 1e-3;
        const Reference r = sine_reference(t, 2.0);
        const double f = r.f + 5.0 * std::sin(31.0 * t);
        const Measurement meas{t, f, s.p1 + 2e4 * std::sin(3.0 * t), s.p2 - 1e4 * std::sin(5.0 * t), 0.04 + f / 1e4};
        out[static_cast<std::size_t>(k - 1)] = ctl.step(meas, r);
      }
    };
    {
      testing::AllocationScope scope;
      drive(*c, first);
      EXPECT_EQ(scope.allocations(), 0u) << c->kind();
    }
    std::vector<Command> second(2000);
    drive(*twin, second);
    for (std::size_t k = 0; k < first.size(); ++k) {
      EXPECT_EQ(first[k].u1, second[k].u1);
      EXPECT_EQ(first[k].u2, second[k].u2);
    }
    EXPECT_NE(c->internals().u_eq[0], 0.0) << c->kind();
  }
}

}  // namespace
}  // namespace pneuforce::controller
