// The simulated rig: seeded and deterministic, ideal mode without noise, 12-bit converters
// with saturation, and no allocation in the loop.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "alloc_counter.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::plant {
namespace {

std::vector<double> run_log(std::uint64_t seed, bool ideal) {
  SimulatedRigOptions options;
  options.seed = seed;
  options.ideal = ideal;
  SimulatedRig rig(simulated_rig_params(), options);
  rig.reset_to_contact(50.0);
  std::vector<double> log;
  for (int k = 0; k < 300; ++k) {
    const RigSample m = rig.read();
    const double u = 0.002 * (80.0 - m.f);  // a little proportional loop, so noise feeds back
    double u1 = 0.0, u2 = 0.0;
    rig.write_and_advance(u, -u, &u1, &u2);
    for (double value : {m.t, m.f, m.p1, m.p2, m.x, u1, u2}) log.push_back(value);
  }
  return log;
}

TEST(SimulatedRig, SameSeedSameLogOtherSeedOtherLog) {
  const std::vector<double> a = run_log(42, false), b = run_log(42, false), c = run_log(43, false);
  EXPECT_EQ(a, b);
  ASSERT_EQ(a.size(), c.size());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differing += a[i] != c[i];
  EXPECT_GT(differing, a.size() / 4);
}

TEST(SimulatedRig, IdealModeHasNoNoiseNoQuantizationNoValveLag) {
  SimulatedRigOptions options;
  options.ideal = true;
  SimulatedRig rig(simulated_rig_params(), options);
  EXPECT_FALSE(rig.model().has_lag);
  EXPECT_DOUBLE_EQ(rig.model().p[ParamId::valve_deadband], 0.0);
  rig.reset_to_contact(50.0);
  for (int k = 0; k < 50; ++k) {
    const RigSample m = rig.read();
    EXPECT_DOUBLE_EQ(m.f, rig.true_contact_force());
    EXPECT_DOUBLE_EQ(m.p1, rig.true_state().p1);
    EXPECT_DOUBLE_EQ(m.p2, rig.true_state().p2);
    EXPECT_DOUBLE_EQ(m.x, rig.true_state().x);
    double u1 = 0.0, u2 = 0.0;
    rig.write_and_advance(0.0123456789, -0.0123456789, &u1, &u2);
    EXPECT_DOUBLE_EQ(u1, 0.0123456789);  // no D/A quantization
    EXPECT_DOUBLE_EQ(u2, -0.0123456789);
  }
  // Two ideal runs with different seeds are identical: nothing random is left.
  EXPECT_EQ(run_log(1, true), run_log(2, true));
}

TEST(SimulatedRig, NoiseHasTheSpecSigma) {
  SimulatedRigOptions options;
  options.sensors.force.bits = 24;  // resolve the noise itself, not the 0.24 N code steps
  SimulatedRig rig(simulated_rig_params(), options);
  rig.reset_to_contact(50.0);
  double sum = 0.0, sum_sq = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const double e = rig.read().f - rig.true_contact_force();
    sum += e;
    sum_sq += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.5, 0.02);
}

TEST(SimulatedRig, TwelveBitQuantizationAndSaturation) {
  const Channel force{-500.0, 500.0, 12, 0.0};
  const double lsb = 1000.0 / 4096.0;
  EXPECT_DOUBLE_EQ(quantize(0.0, force), 0.0);
  EXPECT_DOUBLE_EQ(quantize(0.4 * lsb, force), 0.0);
  EXPECT_DOUBLE_EQ(quantize(0.6 * lsb, force), lsb);
  EXPECT_DOUBLE_EQ(quantize(100.0, force), -500.0 + std::floor(600.0 / lsb + 0.5) * lsb);
  // Every output is a code: lower + k*lsb with k in [0, 4095].
  for (double v = -499.0; v < 499.0; v += 3.7) {
    const double code = (quantize(v, force) + 500.0) / lsb;
    EXPECT_NEAR(code, std::round(code), 1e-9);
    EXPECT_LE(std::fabs(quantize(v, force) - v), 0.5 * lsb + 1e-12);
  }
  // Saturation at both ends of the range.
  EXPECT_DOUBLE_EQ(quantize(1.0e4, force), -500.0 + 4095.0 * lsb);
  EXPECT_DOUBLE_EQ(quantize(-1.0e4, force), -500.0);
  const Channel pressure{0.0, 1.0e6, 12, 0.0};
  EXPECT_DOUBLE_EQ(quantize(-5.0e4, pressure), 0.0);
  EXPECT_DOUBLE_EQ(quantize(2.0e6, pressure), 1.0e6 - 1.0e6 / 4096.0);
  // The D/A: commands come out as codes of -1..1, and clamped.
  SimulatedRig rig(simulated_rig_params(), SimulatedRigOptions{});
  double u1 = 0.0, u2 = 0.0;
  rig.write_and_advance(0.3, 7.0, &u1, &u2);
  EXPECT_DOUBLE_EQ(u1, quantize(0.3, Channel{-1.0, 1.0, 12, 0.0}));
  EXPECT_DOUBLE_EQ(u2, 1.0 - 2.0 / 4096.0);
  rig.write_and_advance(std::nan(""), -7.0, &u1, &u2);
  EXPECT_DOUBLE_EQ(u1, 0.0);  // a non-finite command is the D/A's safe zero
  EXPECT_DOUBLE_EQ(u2, -1.0);
}

TEST(SimulatedRig, OnePeriodAllocatesNothing) {
  SimulatedRig rig(simulated_rig_params(), SimulatedRigOptions{});
  rig.reset_to_contact(50.0);
  testing::AllocationScope scope;
  for (int k = 0; k < 500; ++k) {
    const RigSample m = rig.read();
    const double u = 0.002 * (100.0 - m.f);
    rig.write_and_advance(u, -u, nullptr, nullptr);
  }
  EXPECT_EQ(scope.allocations(), 0u);
}

TEST(SimulatedRig, TimeAdvancesByThePeriod) {
  SimulatedRig rig(simulated_rig_params(), SimulatedRigOptions{});
  for (int k = 0; k < 1000; ++k) rig.write_and_advance(0.0, 0.0, nullptr, nullptr);
  EXPECT_DOUBLE_EQ(rig.time_s(), 1.0);
  EXPECT_DOUBLE_EQ(rig.read().t, 1.0);
}

}  // namespace
}  // namespace pneuforce::plant
