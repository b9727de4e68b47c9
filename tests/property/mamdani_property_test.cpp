// Property: the exact Mamdani centroid is finite and lies inside the output range for any
// valid system and any input (NaN and infinities included), and more sharply inside the
// support of the output sets that fire; the SMFC's four-set tuners give gains inside
// [gain_min, gain_max].
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "pneuforce/controller/fuzzy_tuner.hpp"
#include "pneuforce/controller/mamdani.hpp"
#include "property_random.hpp"

namespace pneuforce::property {
namespace {

using controller::fuzzy::MamdaniSiso;
using controller::fuzzy::Range;
using controller::fuzzy::Rule;
using controller::fuzzy::Trapezoid;

// Four sorted corners around [lo, hi], some of them beyond it, with ties (shoulders,
// triangles, zero-width sets) drawn often on purpose.
Trapezoid random_set(Draw& draw, double lo, double hi) {
  const double w = hi - lo;
  std::array<double, 4> c;
  for (double& v : c) v = draw.uniform(lo - 0.2 * w, hi + 0.2 * w);
  std::sort(c.begin(), c.end());
  if (draw.chance(0.2)) c[1] = c[0];
  if (draw.chance(0.2)) c[2] = c[1];
  if (draw.chance(0.2)) c[3] = c[2];
  return {c[0], c[1], c[2], c[3]};
}

Range random_range(Draw& draw) {
  const double lo = draw.chance(0.5) ? 0.0 : draw.uniform(-1.0e3, 1.0e3);
  return {lo, lo + draw.log_uniform(1.0e-3, 1.0e4)};
}

double random_input(Draw& draw, const Range& r) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  switch (draw.integer(0, 9)) {
    case 0:
      return std::numeric_limits<double>::quiet_NaN();
    case 1:
      return draw.chance(0.5) ? kInf : -kInf;
    case 2:
      return draw.uniform(r.lo - 10.0 * (r.hi - r.lo), r.hi + 10.0 * (r.hi - r.lo));
    default:
      return draw.uniform(r.lo, r.hi);
  }
}

TEST(MamdaniProperty, CentroidOfRandomSystemsLiesInsideTheFiringSupportAndTheRange) {
  constexpr int kSystems = 2000;
  constexpr int kInputs = 25;
  Draw draw(kPropertySeed + 2);
  int fallbacks = 0, evaluations = 0;
  for (int c = 0; c < kSystems; ++c) {
    const Range in_range = random_range(draw), out_range = random_range(draw);
    Trapezoid inputs[controller::fuzzy::kMaxSets], outputs[controller::fuzzy::kMaxSets];
    Rule rules[controller::fuzzy::kMaxRules];
    const int n_in = draw.integer(1, controller::fuzzy::kMaxSets);
    const int n_out = draw.integer(1, controller::fuzzy::kMaxSets);
    const int n_rules = draw.integer(1, controller::fuzzy::kMaxRules);
    for (int i = 0; i < n_in; ++i) inputs[i] = random_set(draw, in_range.lo, in_range.hi);
    for (int i = 0; i < n_out; ++i) outputs[i] = random_set(draw, out_range.lo, out_range.hi);
    for (int r = 0; r < n_rules; ++r) rules[r] = {draw.integer(0, n_in - 1), draw.integer(0, n_out - 1)};
    MamdaniSiso m;
    std::string why;
    ASSERT_TRUE(m.configure({inputs, static_cast<std::size_t>(n_in)}, {outputs, static_cast<std::size_t>(n_out)},
                            {rules, static_cast<std::size_t>(n_rules)}, in_range, out_range, &why))
        << "system " << c << ": " << why;
    for (int k = 0; k < kInputs; ++k) {
      const double z = random_input(draw, in_range);
      const double y = m.evaluate(z);
      ++evaluations;
      ASSERT_TRUE(std::isfinite(y)) << "system " << c << " z " << z;
      ASSERT_GE(y, out_range.lo) << "system " << c << " z " << z;
      ASSERT_LE(y, out_range.hi) << "system " << c << " z " << z;
      // The centroid of a non-empty aggregate lies inside the hull of the supports of the sets
      // that fire, cut to the range; the documented fallback is the range's midpoint.
      std::array<double, controller::fuzzy::kMaxSets> w;
      m.output_strengths(z, w);
      double lo = out_range.hi, hi = out_range.lo;
      for (int o = 0; o < n_out; ++o) {
        if (!(w[o] > 0.0) || outputs[o].d <= out_range.lo || outputs[o].a >= out_range.hi) continue;
        lo = std::min(lo, std::max(outputs[o].a, out_range.lo));
        hi = std::max(hi, std::min(outputs[o].d, out_range.hi));
      }
      if (y == m.fallback() && !(lo < hi && y >= lo && y <= hi)) {
        ++fallbacks;
        continue;
      }
      const double slack = 1e-12 * (out_range.hi - out_range.lo);
      ASSERT_GE(y, lo - slack) << "system " << c << " z " << z;
      ASSERT_LE(y, hi + slack) << "system " << c << " z " << z;
    }
  }
  // Most draws fire something; the fallback is the exception, not the rule.
  EXPECT_LT(fallbacks, evaluations / 2);
}

TEST(MamdaniProperty, FourSetTunersGiveGainsInsideTheirRangeForAnyInput) {
  constexpr int kTuners = 2000;
  Draw draw(kPropertySeed + 3);
  int valid = 0;
  for (int c = 0; c < kTuners; ++c) {
    controller::FuzzySystemConfig config;
    config.input_scale = draw.log_uniform(1.0e-3, 1.0e4);
    config.in_b1 = draw.uniform(1e-6, 0.999);
    config.in_b2 = draw.uniform(config.in_b1, 1.0);
    config.out_b1 = draw.uniform(1e-6, 0.999);
    config.out_b2 = draw.uniform(config.out_b1, 1.0);
    config.gain_min = draw.chance(0.2) ? 0.0 : draw.log_uniform(1e-6, 1e2);
    config.gain_max = draw.chance(0.1) ? config.gain_min : config.gain_min + draw.log_uniform(1e-6, 1e2);
    std::string why;
    if (!config.IsValid(&why)) continue;  // b1 == b2 can be drawn at the ends of the interval
    ++valid;
    const controller::FuzzyGainTuner tuner(config);
    for (int k = 0; k < 25; ++k) {
      const double input = random_input(draw, {-10.0 * config.input_scale, 10.0 * config.input_scale});
      const double gain = tuner.gain(input);
      ASSERT_TRUE(std::isfinite(gain)) << "tuner " << c << " input " << input;
      // gain_min + Y*(gain_max - gain_min) with Y in [0, 1]: exact up to the last bit.
      const double slack = 1e-15 * config.gain_max;
      ASSERT_GE(gain, config.gain_min - slack) << "tuner " << c << " input " << input;
      ASSERT_LE(gain, config.gain_max + slack) << "tuner " << c << " input " << input;
    }
  }
  EXPECT_GT(valid, kTuners * 9 / 10);
}

}  // namespace
}  // namespace pneuforce::property
