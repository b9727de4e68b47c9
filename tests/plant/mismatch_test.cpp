// The simulated rig's mismatch physics: names, refusal of an unknown name with the list, and
// that each mismatch changes what the rig does in the way it says (and allocates nothing).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::plant {
namespace {

TEST(Mismatch, NamesRoundTripAndAnUnknownNameIsRefusedWithTheList) {
  for (const std::string& name : mismatch_names()) {
    const auto m = parse_mismatch(name);
    ASSERT_TRUE(m.has_value()) << name;
    EXPECT_EQ(to_string(*m), name);
  }
  EXPECT_EQ(mismatch_names().size(), 5u);
  EXPECT_FALSE(parse_mismatch("stiction").has_value());
  try {
    parse_mismatch_or_throw("stiction", "--mismatch");
    FAIL() << "an unknown mismatch was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--mismatch"), std::string::npos) << what;
    EXPECT_NE(what.find("'stiction'"), std::string::npos) << what;
    for (const std::string& name : mismatch_names()) EXPECT_NE(what.find(name), std::string::npos) << what;
  }
}

// An ideal rig (no noise) driven open loop by a slow command sine: the true position and p1.
struct RigRun {
  std::vector<double> x, p1, f;
};
RigRun run(Mismatch mismatch, int periods = 3000) {
  SimulatedRigOptions options;
  options.ideal = true;
  options.mismatch = mismatch;
  SimulatedRig rig(simulated_rig_params(), options);
  rig.reset_to_contact(40.0);
  RigRun r;
  for (int k = 0; k < periods; ++k) {
    const RigSample m = rig.read();
    const double u = 0.4 * std::sin(2.0 * 3.14159265358979 * 2.0 * k * 1e-3);
    rig.write_and_advance(u, -u, nullptr, nullptr);
    r.x.push_back(rig.true_state().x);
    r.p1.push_back(rig.true_state().p1);
    r.f.push_back(m.f);
  }
  return r;
}
double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}

TEST(Mismatch, EachOneChangesTheRigAndStaysPhysical) {
  const RigRun none = run(Mismatch::none);
  for (Mismatch m : {Mismatch::lugre, Mismatch::heat_exchange, Mismatch::supply_sag}) {
    const RigRun r = run(m);
    for (std::size_t i = 0; i < r.x.size(); ++i) {
      ASSERT_TRUE(std::isfinite(r.x[i]) && std::isfinite(r.p1[i])) << to_string(m);
      ASSERT_GT(r.p1[i], 0.9e5) << to_string(m);
      ASSERT_LT(r.p1[i], 6.1e5) << to_string(m);
    }
    // Visible, but a perturbation of the same rig (not another rig).
    EXPECT_GT(max_diff(r.x, none.x), 1e-5) << to_string(m);
    EXPECT_LT(max_diff(r.x, none.x), 0.05) << to_string(m);
    EXPECT_GT(max_diff(r.p1, none.p1), 500.0) << to_string(m);
  }
}

TEST(Mismatch, SensorOffsetShiftsOnlyWhatIsReadAndDrifts) {
  const RigRun none = run(Mismatch::none, 2000), off = run(Mismatch::sensor_offset, 2000);
  EXPECT_EQ(none.x, off.x);  // the physics is the same
  const MismatchConstants k;
  EXPECT_NEAR(off.f[0] - none.f[0], k.force_offset_n, 1e-9);
  EXPECT_NEAR(off.f[1999] - none.f[1999], k.force_offset_n + k.force_drift_nps * 1.999, 1e-9);
}

TEST(Mismatch, LugreHasPreSlidingWhereTheStaticMapSticks) {
  // Free of the contact, at rest, a force below coulomb_n: the static map's tanh creeps at a
  // micro-velocity; LuGre's bristles deflect by a fraction of the pre-sliding distance, then stop.
  Params truth = simulated_rig_params();
  for (Mismatch m : {Mismatch::none, Mismatch::lugre}) {
    SimulatedRigOptions options;
    options.ideal = true;
    options.mismatch = m;
    SimulatedRig rig(truth, options);
    State<double> s = rig.true_state();
    s.x = 0.5 * truth[ParamId::contact_m];
    s.v = 0.0;
    s.p2 = 3.0e5;
    const double push = 0.4 * truth[ParamId::static_n];
    s.p1 = truth[ParamId::ambient_pa] +
           (push + rig.model().area2 * (s.p2 - truth[ParamId::ambient_pa])) / rig.model().area1;
    rig.reset_to_state(s);
    for (int k = 0; k < 200; ++k) rig.write_and_advance(0.0, 0.0, nullptr, nullptr);
    const double moved = rig.true_state().x - s.x;
    if (m == Mismatch::lugre) {
      // Pre-sliding: at rest sigma0 z = push, and on the way dz/dx = 1 - sigma0 z / g with
      // g = static_n at low speed, so x = -(g / sigma0) ln(1 - push / static_n).
      const double expected = -MismatchConstants{}.presliding_m * std::log(1.0 - push / truth[ParamId::static_n]);
      EXPECT_NEAR(moved, expected, 0.05 * expected);
    } else {
      EXPECT_GT(std::abs(moved), 0.0);
    }
  }
}

TEST(Mismatch, AnExtendedPeriodAllocatesNothing) {
  for (Mismatch m : {Mismatch::lugre, Mismatch::heat_exchange, Mismatch::supply_sag, Mismatch::sensor_offset}) {
    SimulatedRigOptions options;
    options.mismatch = m;
    SimulatedRig rig(simulated_rig_params(), options);
    rig.reset_to_contact(50.0);
    testing::AllocationScope scope;
    for (int k = 0; k < 100; ++k) {
      const RigSample s = rig.read();
      const double u = 0.002 * (100.0 - s.f);
      rig.write_and_advance(u, -u, nullptr, nullptr);
    }
    EXPECT_EQ(scope.allocations(), 0u) << to_string(m);
  }
}

}  // namespace
}  // namespace pneuforce::plant
