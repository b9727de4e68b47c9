// Physics of docs/plant.md that can be checked by hand: rest, polytropic compression, the
// ISO 6358 flow law at known points, contact, end stops, and the analytic Jacobian the
// Rosenbrock integrator relies on (against finite differences).
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/plant/integrator.hpp"

namespace pneuforce::plant {
namespace {

using P = ParamId;

TEST(Model, ZeroCommandAtRestStaysAtRest) {
  const Model<double> model(reference_params());
  Data<double> data;
  const State<double> start = initial_state(model, 50.0);
  reset(data, start);
  for (int k = 0; k < 1000; ++k) step(model, data, 0.0, 0.0, 1.0e-3);
  EXPECT_NEAR(data.state.x, start.x, 1e-12);
  EXPECT_NEAR(data.state.v, 0.0, 1e-12);
  EXPECT_NEAR(data.state.p1, start.p1, 1e-6);
  EXPECT_NEAR(data.state.p2, start.p2, 1e-6);
  EXPECT_NEAR(model.contact_force(data.state.x, data.state.v), 50.0, 1e-8);
  EXPECT_DOUBLE_EQ(value_of(data.air_used_kg), 0.0);
}

TEST(Model, InitialStateIsTheStaticBalance) {
  const Model<double> model(reference_params());
  const State<double> s = initial_state(model, 120.0);
  EXPECT_DOUBLE_EQ(s.x, 0.040 + 120.0 / 1.0e4);
  EXPECT_DOUBLE_EQ(s.p2, 3.0e5);
  const double a1 = M_PI * 0.032 * 0.032 / 4.0, a2 = M_PI * (0.032 * 0.032 - 0.012 * 0.012) / 4.0;
  EXPECT_NEAR(a1 * (s.p1 - 101325.0) - a2 * (s.p2 - 101325.0), 120.0, 1e-9);
  EXPECT_NEAR(model.derivative(s, 0.0, 0.0).d.v, 0.0, 1e-9);
}

// Both valves closed: each chamber is a closed mass of gas, so p*V^n stays constant while the
// piston moves (here pushed by an unbalanced start).
TEST(Model, ClosedChamberFollowsPolytropicLaw) {
  Params p = reference_params();
  p[P::polytropic_n] = 1.3;
  const Model<double> model(p);
  State<double> s = initial_state(model, 50.0);
  s.p1 += 1.0e5;  // the piston accelerates into the environment and compresses chamber 2
  Data<double> data;
  reset(data, s);
  const double n = 1.3;
  const double c1 = s.p1 * std::pow(model.volume1(s.x), n), c2 = s.p2 * std::pow(model.volume2(s.x), n);
  double travel = 0.0;
  for (int k = 0; k < 200; ++k) {
    step(model, data, 0.0, 0.0, 1.0e-3, reference_integrator());
    const State<double>& now = data.state;
    travel = std::fmax(travel, std::fabs(now.x - s.x));
    EXPECT_NEAR(now.p1 * std::pow(model.volume1(now.x), n) / c1, 1.0, 1e-9) << k;
    EXPECT_NEAR(now.p2 * std::pow(model.volume2(now.x), n) / c2, 1.0, 1e-9) << k;
  }
  EXPECT_GT(travel, 1.0e-3);  // the piston did move
}

TEST(Model, ValveFlowAtKnownPoints) {
  const Model<double> model(reference_params());  // b = 0.3, Ts = T0
  const double c = 1.2e-8, rho0 = 1.185, pu = 6.0e5;
  // Choked: r = 0.1 < b, psi = 1.
  EXPECT_NEAR(model.flow(pu, 0.1 * pu, c), c * rho0 * pu, 1e-15);
  // Subsonic: r = 0.65, z = 0.5, psi = sqrt(0.75).
  EXPECT_NEAR(model.flow(pu, 0.65 * pu, c), c * rho0 * pu * std::sqrt(0.75), 1e-15);
  // Laminar: r = 0.9995, half way from 0.999 to 1.
  const double psi999 = std::sqrt(1.0 - std::pow((0.999 - 0.3) / 0.7, 2));
  EXPECT_NEAR(model.flow(pu, 0.9995 * pu, c), c * rho0 * pu * 0.5 * psi999, 1e-15);
  // Reverse flow is the mirror image; equal pressures give none.
  EXPECT_DOUBLE_EQ(model.flow(0.65 * pu, pu, c), -model.flow(pu, 0.65 * pu, c));
  EXPECT_DOUBLE_EQ(model.flow(pu, pu, c), 0.0);
  // The supply temperature enters as sqrt(T0/Ts).
  Params hot = reference_params();
  hot[P::supply_temp_k] = 4.0 * 293.15;
  EXPECT_NEAR(Model<double>(hot).flow(pu, 0.1 * pu, c), 0.5 * c * rho0 * pu, 1e-15);
}

TEST(Model, PsiIsContinuousAtCriticalRatioAndLaminarLimit) {
  for (double b : {0.1, 0.3, 0.528}) {
    Params p = reference_params();
    p[P::critical_ratio] = b;
    const Model<double> model(p);
    const double eps = 1e-9;
    EXPECT_NEAR(model.psi(b - eps), model.psi(b + eps), 1e-6) << b;
    EXPECT_NEAR(model.psi(0.999 - eps), model.psi(0.999 + eps), 1e-6) << b;
    EXPECT_DOUBLE_EQ(model.psi(1.0), 0.0);
    EXPECT_DOUBLE_EQ(model.psi(0.0), 1.0);
  }
}

TEST(Model, NoContactForceBelowContactPosition) {
  const Model<double> model(reference_params());
  EXPECT_DOUBLE_EQ(model.contact_force(0.040 - 1e-6, -0.5), 0.0);
  EXPECT_DOUBLE_EQ(model.contact_force(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(model.contact_force(0.040, 1.0), 0.0);
  EXPECT_NEAR(model.contact_force(0.045, 0.0), 50.0, 1e-9);
  // Free piston, valves closed: no contact force ever reaches the sensor.
  State<double> s;
  s.x = 0.02;
  s.p1 = s.p2 = 101325.0;
  Data<double> data;
  reset(data, s);
  for (int k = 0; k < 100; ++k) {
    step(model, data, 0.0, 0.0, 1.0e-3);
    EXPECT_DOUBLE_EQ(model.contact_force(data.state.x, data.state.v), 0.0);
  }
}

// Full supply on one side and exhaust on the other, into a soft environment: the piston runs
// into the end stop and the stop holds it within a millimetre; then the same the other way.
TEST(Model, EndStopsKeepPistonWithinAMillimetreOfTheStroke) {
  Params p = reference_params();
  p[P::stiffness_npm] = 1.0e2;
  const Model<double> model(p);
  Data<double> data;
  reset(data, initial_state(model, 0.0));
  double x_max = -1.0, x_min = 1.0;
  for (int k = 0; k < 1500; ++k) {
    step(model, data, 1.0, -1.0, 1.0e-3);
    x_max = std::fmax(x_max, data.state.x);
  }
  for (int k = 0; k < 1500; ++k) {
    step(model, data, -1.0, 1.0, 1.0e-3);
    x_min = std::fmin(x_min, data.state.x);
  }
  EXPECT_GT(x_max, 0.100 - 1e-3);
  EXPECT_LT(x_max, 0.100 + 1e-3);
  EXPECT_LT(x_min, 1e-3);
  EXPECT_GT(x_min, -1e-3);
}

TEST(Model, DeadbandAndClamp) {
  Params p = reference_params();
  p[P::valve_deadband] = 0.02;
  const Model<double> model(p);
  EXPECT_DOUBLE_EQ(model.deadband(0.02), 0.0);
  EXPECT_DOUBLE_EQ(model.deadband(-0.01), 0.0);
  EXPECT_NEAR(model.deadband(0.51), 0.5, 1e-15);
  EXPECT_NEAR(model.deadband(-0.51), -0.5, 1e-15);
  EXPECT_DOUBLE_EQ(model.deadband(3.0), 1.0);
  EXPECT_DOUBLE_EQ(model.deadband(-3.0), -1.0);
}

// The analytic Jacobian of rates() against central differences, at states covering stick,
// Stribeck, sliding, fill, exhaust, choked, subsonic and laminar flow, contact and end stops.
TEST(Model, AnalyticJacobianMatchesFiniteDifferences) {
  const Model<double> model(simulated_rig_params());
  struct Case {
    double x, v, p1, p2, xi1, xi2;
  };
  const Case cases[] = {{0.045, 0.0, 3.3e5, 3.0e5, 0.2, -0.2},      {0.050, 0.001, 5.99e5, 1.2e5, 0.5, -0.5},
                        {0.060, -0.008, 4.0e5, 5.999e5, -0.3, 0.3}, {0.030, 0.05, 1.015e5, 2.0e5, -0.1, 0.05},
                        {0.070, -0.2, 2.5e5, 2.5e5, 0.05, -0.7},    {0.1002, 0.01, 5.0e5, 1.0e5, 1.0, -1.0},
                        {-0.0003, -0.02, 1.2e5, 5.0e5, -1.0, 1.0}};
  for (const Case& c : cases) {
    State<double> s{c.x, c.v, c.p1, c.p2, c.xi1, c.xi2};
    StiffJacobian<double> j;
    model.rates(s, 0.1, -0.1, &j);
    auto slope = [&](double State<double>::*field, double State<double>::*by, double h) {
      State<double> a = s, b = s;
      a.*by -= h;
      b.*by += h;
      return (model.rates(b, 0.1, -0.1, nullptr).d.*field - model.rates(a, 0.1, -0.1, nullptr).d.*field) / (2.0 * h);
    };
    auto expect = [&](double analytic, double numeric, const char* what) {
      EXPECT_NEAR(analytic, numeric, 1e-5 * std::fabs(numeric) + 1e-6) << what << " at x=" << c.x << " v=" << c.v;
    };
    using S = State<double>;
    expect(j.vx, slope(&S::v, &S::x, 1e-9), "dv/dx");
    expect(j.vv, slope(&S::v, &S::v, 1e-8), "dv/dv");
    expect(j.vp1, slope(&S::v, &S::p1, 1.0), "dv/dp1");
    expect(j.vp2, slope(&S::v, &S::p2, 1.0), "dv/dp2");
    expect(j.p1x, slope(&S::p1, &S::x, 1e-9), "dp1/dx");
    expect(j.p1v, slope(&S::p1, &S::v, 1e-8), "dp1/dv");
    expect(j.p1p1, slope(&S::p1, &S::p1, 1.0e-2), "dp1/dp1");
    expect(j.p1xi, slope(&S::p1, &S::xi1, 1e-7), "dp1/dxi1");
    expect(j.p2x, slope(&S::p2, &S::x, 1e-9), "dp2/dx");
    expect(j.p2v, slope(&S::p2, &S::v, 1e-8), "dp2/dv");
    expect(j.p2p2, slope(&S::p2, &S::p2, 1.0e-2), "dp2/dp2");
    expect(j.p2xi, slope(&S::p2, &S::xi2, 1e-7), "dp2/dxi2");
    expect(j.xixi, slope(&S::xi1, &S::xi1, 1e-6), "dxi/dxi");
  }
}

}  // namespace
}  // namespace pneuforce::plant
