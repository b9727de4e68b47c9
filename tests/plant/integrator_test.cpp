// The integrators: double and ceres::Jet give the same trajectory (identification
// differentiates through the plant), the production integrator stays finite for every
// parameter set inside the identification bounds, one period allocates nothing, and the
// options validate themselves.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "alloc_counter.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::plant {
namespace {

using P = ParamId;
using Jet2 = ceres::Jet<double, 2>;

// Commands like a controller's: a slow swing plus a period-to-period flip.
double command(int k) { return 0.1 * std::sin(0.004 * k) + ((k & 1) ? 0.03 : -0.03); }

void expect_same_trajectory(const IntegratorOptions& options) {
  const Params p = simulated_rig_params();
  ParameterSet<Jet2> pj;
  for (int i = 0; i < kParamCount; ++i)
    pj.values[static_cast<std::size_t>(i)] = Jet2(p.values[static_cast<std::size_t>(i)]);
  pj[P::mass_kg].v[0] = 1.0;        // d/d mass
  pj[P::stiffness_npm].v[1] = 1.0;  // d/d K
  const Model<double> md(p);
  const Model<Jet2> mj(pj);
  Data<double> dd;
  Data<Jet2> dj;
  reset(dd, initial_state(md, 50.0));
  reset(dj, initial_state(mj, Jet2(50.0)));
  for (int k = 0; k < 1500; ++k) {
    const double u = command(k);
    step(md, dd, u, -u, 1.0e-3, options);
    step(mj, dj, Jet2(u), Jet2(-u), 1.0e-3, options);
    ASSERT_NEAR(dj.state.x.a, dd.state.x, 1e-12) << k;
    ASSERT_NEAR(dj.state.p1.a, dd.state.p1, 1e-11 * dd.state.p1) << k;  // rounding only
    ASSERT_NEAR(dj.state.p2.a, dd.state.p2, 1e-11 * dd.state.p2) << k;
    ASSERT_TRUE(std::isfinite(dj.state.x.v[0]) && std::isfinite(dj.state.x.v[1])) << k;
  }
  EXPECT_EQ(dj.steps, dd.steps);
  // The derivative part is the derivative of the trajectory: compare with a finite difference
  // by K (the force is sensitive to it at every step).
  Params p_plus = p;
  const double dk = 1.0;
  p_plus[P::stiffness_npm] += dk;
  const Model<double> m_plus(p_plus);
  Data<double> d_plus;
  reset(d_plus, initial_state(m_plus, 50.0));
  for (int k = 0; k < 1500; ++k) step(m_plus, d_plus, command(k), -command(k), 1.0e-3, options);
  const double numeric = (d_plus.state.x - dd.state.x) / dk;
  EXPECT_NEAR(dj.state.x.v[1], numeric, 0.02 * std::fabs(numeric) + 1e-12);
}

TEST(Integrator, DoubleAndJetGiveTheSameTrajectoryProduction) { expect_same_trajectory({}); }

TEST(Integrator, DoubleAndJetGiveTheSameTrajectoryRk4) {
  IntegratorOptions rk4;
  rk4.method = Method::rk4;
  rk4.max_step_s = 1.0e-4;
  expect_same_trajectory(rk4);
}

// Random parameter sets inside the identification bounds (log-uniform where the range spans
// decades), random commands: the production integrator must stay finite.
TEST(Integrator, FiniteAcrossTheIdentificationBounds) {
  NormalSource rng(20261213);
  for (int trial = 0; trial < 120; ++trial) {
    Params p = reference_params();
    for (const ParamInfo& row : param_table()) {
      const double u = rng.uniform();
      const bool log_scale = row.lower > 0.0 && row.upper / row.lower > 100.0;
      p[row.id] = log_scale ? row.lower * std::pow(row.upper / row.lower, u) : row.lower + u * (row.upper - row.lower);
    }
    // The few couplings is_valid() requires between parameters.
    p[P::rod_m] = std::fmin(p[P::rod_m], 0.9 * p[P::bore_m]);
    p[P::contact_m] = std::fmin(p[P::contact_m], 0.9 * p[P::stroke_m]);
    if (!(p[P::supply_pa] > p[P::ambient_pa])) p[P::supply_pa] = 2.0 * p[P::ambient_pa];
    std::string why;
    ASSERT_TRUE(is_valid(p, &why)) << why;
    const Model<double> model(p);
    Data<double> data;
    reset(data, initial_state(model, 50.0 * rng.uniform()));
    for (int k = 0; k < 300; ++k) {
      const double u1 = 2.0 * rng.uniform() - 1.0, u2 = 2.0 * rng.uniform() - 1.0;
      step(model, data, u1, u2, 1.0e-3);
      const State<double>& s = data.state;
      ASSERT_TRUE(std::isfinite(s.x) && std::isfinite(s.v) && std::isfinite(s.p1) && std::isfinite(s.p2) &&
                  std::isfinite(s.xi1) && std::isfinite(s.xi2))
          << "trial " << trial << " period " << k << "\n"
          << params_to_toml(p);
    }
  }
}

TEST(Integrator, OnePlantPeriodAllocatesNothing) {
  const Model<double> model(simulated_rig_params());
  Data<double> data;
  reset(data, initial_state(model, 50.0));
  IntegratorOptions rk4;
  rk4.method = Method::rk4;
  testing::AllocationScope scope;
  for (int k = 0; k < 200; ++k) step(model, data, command(k), -command(k), 1.0e-3);
  for (int k = 0; k < 20; ++k) step(model, data, command(k), -command(k), 1.0e-3, rk4);
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(Integrator, OptionsValidateThemselves) {
  std::string why;
  EXPECT_TRUE(IntegratorOptions{}.IsValid(&why)) << why;
  EXPECT_TRUE(reference_integrator().IsValid(&why)) << why;
  IntegratorOptions bad;
  bad.max_step_s = 0.0;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_step_s"), std::string::npos);
  bad = IntegratorOptions{};
  bad.pressure_tol_pa = -1.0;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("tolerance"), std::string::npos);
  bad = IntegratorOptions{};
  bad.min_step_s = 1.0;
  EXPECT_FALSE(bad.IsValid(&why));
}

TEST(Integrator, AirUseIsTheIntegralOfTheFillFlow) {
  // Chamber 1 filling at a constant choked rate for a moment: air = mdot * t.
  const Model<double> model(reference_params());
  State<double> s = initial_state(model, 50.0);
  s.p1 = 1.2e5;  // r = 0.2 < b: choked while it stays below 0.3 * ps
  Data<double> data;
  reset(data, s);
  step(model, data, 1.0, 0.0, 1.0e-4, reference_integrator());
  const double choked = 1.2e-8 * 1.185 * 6.0e5;
  EXPECT_NEAR(data.air_used_kg, choked * 1.0e-4, 1e-12);
}

}  // namespace
}  // namespace pneuforce::plant
