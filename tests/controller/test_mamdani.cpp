// The exact Mamdani engine against hand-worked centroids and against brute-force integration
// of the aggregated set at a million points.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"
#include "pneuforce/controller/mamdani.hpp"

namespace pneuforce::controller {
namespace {

using fuzzy::MamdaniSiso;
using fuzzy::Trapezoid;

MamdaniSiso four_set(double in_b1, double in_b2, double out_b1, double out_b2) {
  FuzzySystemConfig c;
  c.in_b1 = in_b1;
  c.in_b2 = in_b2;
  c.out_b1 = out_b1;
  c.out_b2 = out_b2;
  return make_four_set_system(c);
}

// Midpoint rule over the output range at n points (area: the integral of the aggregate).
double brute_force_centroid(const MamdaniSiso& m, double z, int n, bool* empty, double* area_out = nullptr) {
  const double lo = m.output_range().lo, hi = m.output_range().hi, h = (hi - lo) / n;
  double area = 0.0, moment = 0.0;
  for (int k = 0; k < n; ++k) {
    const double y = lo + (k + 0.5) * h;
    const double mu = m.aggregated(z, y);
    area += mu;
    moment += mu * y;
  }
  *empty = !(area > 0.0);
  if (area_out) *area_out = area * h;
  return moment / area;
}

TEST(Mamdani, HandWorkedUniformPartition) {
  const auto m = four_set(1.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0);
  // z = 0: only Zero fires, fully: the half triangle (0, 0, 1/3) has its centroid at 1/9.
  EXPECT_NEAR(m.evaluate(0.0), 1.0 / 9.0, 1e-15);
  // z = 1: Large (2/3, 1, 1), centroid (2/3 + 1 + 1)/3 = 8/9.
  EXPECT_NEAR(m.evaluate(1.0), 8.0 / 9.0, 1e-15);
  // z = 1/3: Small alone, the triangle (0, 1/3, 2/3): centroid 1/3.
  EXPECT_NEAR(m.evaluate(1.0 / 3.0), 1.0 / 3.0, 1e-15);
  // z = 1/6: Zero and Small at 1/2. The aggregate is 1/2 on [0, 1/2], then falls to 0 at 2/3:
  // area 1/4 + 1/24 = 7/24, moment 1/16 + (1/24)(5/9) = 37/432, centroid 37/126.
  EXPECT_NEAR(m.evaluate(1.0 / 6.0), 37.0 / 126.0, 1e-15);
  // Symmetry of the uniform partition: Y(1 - z) = 1 - Y(z).
  for (double z : {0.05, 0.2, 0.4, 0.45}) EXPECT_NEAR(m.evaluate(1.0 - z), 1.0 - m.evaluate(z), 1e-14) << z;
  // Inputs outside [0, 1] are clamped.
  EXPECT_EQ(m.evaluate(-3.0), m.evaluate(0.0));
  EXPECT_EQ(m.evaluate(7.0), m.evaluate(1.0));
}

TEST(Mamdani, HandWorkedCrossingOfTwoClippedSets) {
  // Both input sets are full everywhere; outputs A = (0, 0.5, 1) clipped at 1 and
  // B = (0.6, 0.8, 0.8, 1.0) also full. max(A, B) on [0.6, 1] crosses where A falls and B
  // rises: 2(1 - y) = 5(y - 0.6) at y = 5/7.
  const Trapezoid in[2] = {{0, 0, 1, 1}, {0, 0, 1, 1}};
  const Trapezoid out[2] = {Trapezoid::triangle(0.0, 0.5, 1.0), Trapezoid::triangle(0.6, 0.8, 1.0)};
  const fuzzy::Rule rules[2] = {{0, 0}, {1, 1}};
  MamdaniSiso m;
  std::string why;
  ASSERT_TRUE(m.configure(in, out, rules, {0, 1}, {0, 1}, &why)) << why;
  // Pieces: A on [0, 5/7], B on [5/7, 1]. A: area of the rising half 1/4 (moment 1/12), the
  // falling part from 0.5 to 5/7 (values 1 -> 4/7); B: from 5/7 (4/7) up to 0.8 (1) down to 1 (0).
  auto seg = [](double y0, double v0, double y1, double v1, double& a, double& mo) {
    a += 0.5 * (y1 - y0) * (v0 + v1);
    mo += (y1 - y0) * (y0 * (2 * v0 + v1) + y1 * (v0 + 2 * v1)) / 6.0;
  };
  double a = 0, mo = 0;
  seg(0.0, 0.0, 0.5, 1.0, a, mo);
  seg(0.5, 1.0, 5.0 / 7.0, 4.0 / 7.0, a, mo);
  seg(5.0 / 7.0, 4.0 / 7.0, 0.8, 1.0, a, mo);
  seg(0.8, 1.0, 1.0, 0.0, a, mo);
  EXPECT_NEAR(m.evaluate(0.5), mo / a, 1e-15);
  bool empty = false;
  EXPECT_NEAR(m.evaluate(0.5), brute_force_centroid(m, 0.5, 1000000, &empty), 1e-9);
}

TEST(Mamdani, NoRuleFiresGivesTheMidpoint) {
  const Trapezoid in[1] = {Trapezoid::triangle(0.2, 0.3, 0.4)};
  const Trapezoid out[1] = {Trapezoid::triangle(0.0, 0.1, 0.2)};
  const fuzzy::Rule rules[1] = {{0, 0}};
  MamdaniSiso m;
  ASSERT_TRUE(m.configure(in, out, rules, {0, 1}, {-2, 4}, nullptr));
  EXPECT_EQ(m.evaluate(0.9), 1.0);  // midpoint of [-2, 4]
  EXPECT_EQ(m.evaluate(std::nan("")), 1.0);
  EXPECT_NEAR(m.evaluate(0.3), 0.1, 1e-15);
}

TEST(Mamdani, ConfigureRefusesBadSystems) {
  const Trapezoid good[1] = {Trapezoid::triangle(0.0, 0.5, 1.0)};
  const Trapezoid bad[1] = {{0.5, 0.2, 0.6, 0.9}};
  const fuzzy::Rule rule[1] = {{0, 0}}, wrong[1] = {{0, 3}};
  MamdaniSiso m;
  std::string why;
  EXPECT_FALSE(m.configure(bad, good, rule, {0, 1}, {0, 1}, &why));
  EXPECT_NE(why.find("a <= b"), std::string::npos);
  EXPECT_FALSE(m.configure(good, good, wrong, {0, 1}, {0, 1}, &why));
  EXPECT_FALSE(m.configure(good, good, rule, {1, 1}, {0, 1}, &why));
  EXPECT_TRUE(m.configure(good, good, rule, {0, 1}, {0, 1}, &why));
}

TEST(Mamdani, MatchesBruteForceOnRandomPartitions) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto breakpoints = [&] {
    double b1 = 0.02 + 0.96 * unit(rng), b2 = 0.02 + 0.96 * unit(rng);
    if (b1 > b2) std::swap(b1, b2);
    if (b2 - b1 < 1e-3) b2 = std::min(0.999, b1 + 1e-3);
    return std::pair{b1, b2};
  };
  double worst = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const auto [i1, i2] = breakpoints();
    const auto [o1, o2] = breakpoints();
    const auto m = four_set(i1, i2, o1, o2);
    const double z = trial < 4 ? (trial == 0 ? 0.0 : trial == 1 ? 1.0 : trial == 2 ? i1 : i2) : unit(rng);
    bool empty = true;
    const double reference = brute_force_centroid(m, z, 1000000, &empty);
    ASSERT_FALSE(empty);
    const double exact = m.evaluate(z);
    worst = std::max(worst, std::fabs(exact - reference));
    ASSERT_NEAR(exact, reference, 1e-9) << "in (" << i1 << ", " << i2 << ") out (" << o1 << ", " << o2 << ") z " << z;
  }
  RecordProperty("worst_abs_error", std::to_string(worst));
}

TEST(Mamdani, MatchesBruteForceOnRandomTrapezoidSystems) {
  // Arbitrary sets and rules: overlaps of several clipped sets, gaps, shoulders, sets that
  // stick out of the output range.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto random_set = [&] {
    double v[4];
    for (double& x : v) x = -0.2 + 1.4 * unit(rng);
    std::sort(v, v + 4);
    if (unit(rng) < 0.2) v[1] = v[0];  // left shoulder
    if (unit(rng) < 0.2) v[2] = v[1];  // triangle
    return Trapezoid{v[0], v[1], v[2], v[3]};
  };
  for (int trial = 0; trial < 30; ++trial) {
    const int n_in = 1 + static_cast<int>(unit(rng) * 5), n_out = 1 + static_cast<int>(unit(rng) * 5);
    std::vector<Trapezoid> in, out;
    for (int i = 0; i < n_in; ++i) in.push_back(random_set());
    for (int i = 0; i < n_out; ++i) out.push_back(random_set());
    std::vector<fuzzy::Rule> rules;
    for (int i = 0; i < n_in; ++i) rules.push_back({i, static_cast<int>(unit(rng) * n_out) % n_out});
    MamdaniSiso m;
    std::string why;
    ASSERT_TRUE(m.configure(in, out, rules, {0, 1}, {0, 1}, &why)) << why;
    const double z = unit(rng);
    bool empty = false;
    double area = 0.0;
    constexpr int kPoints = 1000000;
    const double reference = brute_force_centroid(m, z, kPoints, &empty, &area);
    const double exact = m.evaluate(z);
    ASSERT_TRUE(std::isfinite(exact));
    if (empty) {
      EXPECT_EQ(exact, 0.5) << trial;
    } else {
      // A shoulder (a == b or c == d) inside the range is a jump of the aggregate, where the
      // midpoint rule errs by up to h/2 in area and in moment (|y| <= 1.2): that, not the
      // engine, bounds the agreement. Continuous aggregates agree to 1e-9 (test above).
      const double h = 1.0 / kPoints, jumps = 2.0 * n_out;
      EXPECT_NEAR(exact, reference, 1e-9 + jumps * h * 2.2 / area) << trial;
    }
  }
}

TEST(Mamdani, ClosedFormsAgreeWithTheSweep) {
  // evaluate() integrates one set or two neighbours in closed form; the sweep is the general
  // algorithm. Both are exact, so they agree to rounding on every partition and input.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    double b[4];
    for (double& v : b) v = 0.01 + 0.98 * unit(rng);
    std::sort(b, b + 2);
    std::sort(b + 2, b + 4);
    if (b[0] == b[1] || b[2] == b[3]) continue;
    const auto m = four_set(b[0], b[1], b[2], b[3]);
    for (int k = 0; k <= 100; ++k) {
      const double z = trial % 2 ? unit(rng) : k / 100.0;
      EXPECT_NEAR(m.evaluate(z), m.evaluate_by_sweep(z), 1e-13) << trial << " " << z;
    }
  }
}

TEST(Mamdani, EvaluateAllocatesNothingAndIsDeterministic) {
  const auto m = four_set(0.2, 0.7, 0.4, 0.6);
  double sum = 0.0;
  {
    testing::AllocationScope scope;
    for (int k = 0; k <= 1000; ++k) sum += m.evaluate(k / 1000.0);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  double again = 0.0;
  for (int k = 0; k <= 1000; ++k) again += m.evaluate(k / 1000.0);
  EXPECT_EQ(sum, again);
}

TEST(FuzzyGainTuner, NormalizesAndDenormalizes) {
  FuzzySystemConfig c;
  c.input_scale = 10.0;
  c.gain_min = 2.0;
  c.gain_max = 5.0;
  const FuzzyGainTuner t(c);
  EXPECT_NEAR(t.gain(0.0), 2.0 + 3.0 / 9.0, 1e-14);         // Y(0) = 1/9
  EXPECT_NEAR(t.gain(-1e6), 2.0 + 3.0 * 8.0 / 9.0, 1e-14);  // |input| clamped to the scale
  EXPECT_EQ(t.gain(-4.0), t.gain(4.0));
  EXPECT_NEAR(t.gain(10.0 / 3.0), 3.0, 1e-14);  // Small at its peak: Y = 1/3
}

}  // namespace
}  // namespace pneuforce::controller
