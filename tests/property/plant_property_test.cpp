// Property: every parameter set inside the identification bounds simulates to a finite state
// with the piston inside the stroke (up to the end-stop margin the episodes use) and both
// chamber pressures between ambient and supply, up to a small overshoot (docs/reliability.md,
// "Property tests"), under random valve commands of the kind the controllers issue.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "property_random.hpp"

namespace pneuforce::property {
namespace {

using plant::ParamId;

// Every identified-by-default parameter drawn inside its identification bounds (log-uniform
// where the bounds span decades), the others at the simulated rig's values. contact_m is drawn
// inside the stroke, which is_valid requires, and the physical checks must accept the draw.
plant::Params random_plant(Draw& draw) {
  plant::Params p = plant::simulated_rig_params();
  for (const plant::ParamInfo& info : plant::param_table()) {
    if (!info.identified_by_default) continue;
    double lo = info.lower, hi = info.upper;
    if (info.id == ParamId::contact_m) hi = std::min(hi, 0.9 * p[ParamId::stroke_m]);
    p[info.id] = (lo > 0.0 && hi / lo > 100.0) ? draw.log_uniform(lo, hi) : draw.uniform(lo, hi);
  }
  return p;
}

// An initial force the environment can take with the piston still inside the stroke.
double random_initial_force(Draw& draw, const plant::Params& p) {
  const double room_m = p[ParamId::stroke_m] - p[ParamId::contact_m];
  return std::min(draw.uniform(0.0, 200.0), 0.5 * room_m * p[ParamId::stiffness_npm]);
}

struct Bounds {
  double stroke_margin_m;  // end-stop penetration allowed
  double below_ambient;    // pressure excursions allowed, in units of (ps - pa)
  double above_supply;
};

struct Extremes {
  double worst_low = 0.0, worst_high = 0.0;  // pressure excursions in units of (ps - pa)
  double worst_x = 0.0;                      // end-stop penetration, m
};

std::string describe(const plant::Params& p) {
  std::ostringstream out;
  for (const plant::ParamInfo& info : plant::param_table())
    if (info.identified_by_default) out << info.name << "=" << p[info.id] << " ";
  return out.str();
}

// Commands with the controllers' signs: valve 1 fills while valve 2 exhausts and back, each
// with its own random opening, now and then both closed.
void random_commands(Draw& draw, double& u1, double& u2) {
  if (draw.chance(0.1)) {
    u1 = u2 = 0.0;
    return;
  }
  const double sign = draw.chance(0.5) ? 1.0 : -1.0;
  u1 = sign * draw.uniform(0.0, 1.0);
  u2 = -sign * draw.uniform(0.0, 1.0);
}

// Checks the state after one period; false (with a gtest failure) on the first violation.
bool check_state(const plant::SimulatedRig& rig, const plant::Params& p, const Bounds& b, Extremes& seen, int c,
                 int k) {
  const plant::State<double>& s = rig.true_state();
  const double pa = p[ParamId::ambient_pa], ps = p[ParamId::supply_pa];
  const double span = ps - pa, stroke = p[ParamId::stroke_m];
  const std::string where = "case " + std::to_string(c) + " period " + std::to_string(k) + ": " + describe(p);
  const bool finite = std::isfinite(s.x) && std::isfinite(s.v) && std::isfinite(s.p1) && std::isfinite(s.p2);
  EXPECT_TRUE(finite) << where;
  seen.worst_x = std::max({seen.worst_x, -s.x, s.x - stroke});
  seen.worst_low = std::max(seen.worst_low, (pa - std::min(s.p1, s.p2)) / span);
  seen.worst_high = std::max(seen.worst_high, (std::max(s.p1, s.p2) - ps) / span);
  EXPECT_GE(s.x, -b.stroke_margin_m) << where;
  EXPECT_LE(s.x, stroke + b.stroke_margin_m) << where;
  EXPECT_GE(std::min(s.p1, s.p2), pa - b.below_ambient * span) << where;
  EXPECT_LE(std::max(s.p1, s.p2), ps + b.above_supply * span) << where;
  return finite && s.x >= -b.stroke_margin_m && s.x <= stroke + b.stroke_margin_m &&
         std::min(s.p1, s.p2) >= pa - b.below_ambient * span && std::max(s.p1, s.p2) <= ps + b.above_supply * span;
}

void print_extremes(const char* what, int cases, int periods, const Extremes& seen) {
  std::printf(
      "[ property ] %s, %d plants x %d periods: worst end-stop penetration %.3g m, pressure "
      "below ambient %.3g, above supply %.3g of (ps - pa)\n",
      what, cases, periods, seen.worst_x, seen.worst_low, seen.worst_high);
}

// Open loop, random commands held for 1 to 150 periods: the piston slams into the end stops
// (springs of stop_stiffness_npm) and a chamber whose exhaust conductance is drawn far below
// the other valve's fill conductance (the bounds allow 1e4) is compressed past supply, as a
// real cylinder with a throttled exhaust is. The bounds here are physical limits, far below
// what a numerical failure produces (metres, negative or unbounded pressures):
// penetration <= 5 mm (the end stop stops ~400 N and the moving mass at 1e6 N/m), pressure
// >= ambient - 5% and <= supply + (ps - pa) (the force balance with the other chamber at
// supply allows p <= pa + (A1/A2)(ps - pa), plus the mass's overshoot).
TEST(PlantProperty, RandomPlantsUnderRandomCommandsStayFiniteAndPhysical) {
  constexpr int kCases = 200;
  constexpr int kPeriods = 1000;  // 1 s at 1 kHz
  const Bounds bounds{5.0e-3, 0.05, 1.0};
  Draw draw(kPropertySeed);
  Extremes seen;
  for (int c = 0; c < kCases; ++c) {
    const plant::Params p = random_plant(draw);
    std::string why;
    ASSERT_TRUE(plant::is_valid(p, &why)) << "case " << c << ": a draw inside the bounds is not valid: " << why;
    plant::SimulatedRigOptions options;
    options.seed = static_cast<std::uint64_t>(c) + 1;
    plant::SimulatedRig rig(p, options);
    rig.reset_to_contact(random_initial_force(draw, p));
    double u1 = 0.0, u2 = 0.0;
    int hold = 0;
    for (int k = 0; k < kPeriods; ++k) {
      if (hold-- <= 0) {
        random_commands(draw, u1, u2);
        hold = draw.integer(1, 150);
      }
      rig.write_and_advance(u1, u2, nullptr, nullptr);
      ASSERT_TRUE(check_state(rig, p, bounds, seen, c, k));
    }
  }
  print_extremes("open loop", kCases, kPeriods, seen);
}

// Closed loop under the PI baseline (how identification experiments and tuning drive the
// model): random force steps the environment can take inside the stroke. Here the piston stays
// within the episodes' 1 mm end-stop margin, no pressure falls more than 5% of (ps - pa) below
// ambient, and none rises more than 25% above supply: the valves are complementary, but an
// exhaust conductance drawn 50x below the fill one still lets the filling chamber push the
// other one past supply for a moment (0.12 of (ps - pa) was the worst seen).
TEST(PlantProperty, RandomPlantsUnderThePiLoopStayInsideTheStrokeAndPressureRange) {
  constexpr int kCases = 200;
  constexpr int kPeriods = 1500;
  const Bounds bounds{1.0e-3, 0.05, 0.25};
  Draw draw(kPropertySeed + 1);
  Extremes seen;
  for (int c = 0; c < kCases; ++c) {
    const plant::Params p = random_plant(draw);
    std::string why;
    ASSERT_TRUE(plant::is_valid(p, &why)) << "case " << c << ": " << why;
    plant::SimulatedRigOptions options;
    options.seed = static_cast<std::uint64_t>(c) + 1;
    plant::SimulatedRig rig(p, options);
    const double f_max =
        std::min(300.0, 0.5 * (p[ParamId::stroke_m] - p[ParamId::contact_m]) * p[ParamId::stiffness_npm]);
    controller::Reference ref{std::min(50.0, f_max)};
    rig.reset_to_contact(ref.f);
    controller::PiController pi(controller::PiConfig{});
    plant::RigSample m = rig.read();
    pi.reset({m.t, m.f, m.p1, m.p2, m.x}, ref);
    for (int k = 0; k < kPeriods; ++k) {
      if (k % 250 == 0) ref.f = draw.uniform(std::min(20.0, f_max), f_max);
      m = rig.read();
      const controller::Command u = pi.step({m.t, m.f, m.p1, m.p2, m.x}, ref);
      rig.write_and_advance(u.u1, u.u2, nullptr, nullptr);
      ASSERT_TRUE(check_state(rig, p, bounds, seen, c, k));
    }
  }
  print_extremes("PI loop", kCases, kPeriods, seen);
}

}  // namespace
}  // namespace pneuforce::property
