// Plant variants for robust tuning: seeded, inside the physical bounds, with the covariance asked.
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/robust.hpp"

namespace pneuforce::tune {
namespace {

using plant::ParamId;

PlantUncertainty two_parameter_uncertainty() {
  PlantUncertainty u;
  u.ids = {ParamId::mass_kg, ParamId::stiffness_npm};
  u.covariance.resize(2, 2);
  // sd 0.05 kg and 500 N/m, correlation 0.6.
  u.covariance << 0.0025, 0.6 * 0.05 * 500.0, 0.6 * 0.05 * 500.0, 250000.0;
  return u;
}

TEST(Robust, NominalFirstThenSeededDraws) {
  RobustOptions o;
  o.variants = 5;
  o.payloads_kg = {0.0, 1.5};
  const auto nominal = plant::simulated_rig_params();
  const auto a = draw_variants(nominal, two_parameter_uncertainty(), o);
  const auto b = draw_variants(nominal, two_parameter_uncertainty(), o);
  ASSERT_EQ(a.size(), 6u);
  EXPECT_EQ(a[0].name, "nominal");
  EXPECT_EQ(a[0].params.values, nominal.values);
  EXPECT_EQ(a[0].payload_offset_kg, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].params.values, b[i].params.values);  // same seed, same plants
    EXPECT_TRUE(a[i].payload_offset_kg == 0.0 || a[i].payload_offset_kg == 1.5);
    // Only the uncertain parameters move.
    EXPECT_EQ(a[i].params[ParamId::bore_m], nominal[ParamId::bore_m]);
  }
  EXPECT_NE(a[1].params[ParamId::mass_kg], nominal[ParamId::mass_kg]);
  o.seed = 2;
  EXPECT_NE(draw_variants(nominal, two_parameter_uncertainty(), o)[1].params[ParamId::mass_kg],
            a[1].params[ParamId::mass_kg]);
}

TEST(Robust, DrawsFollowTheCovariance) {
  RobustOptions o;
  o.variants = 4000;
  const auto nominal = plant::simulated_rig_params();
  const auto v = draw_variants(nominal, two_parameter_uncertainty(), o);
  double m0 = 0, m1 = 0;
  for (std::size_t i = 1; i < v.size(); ++i) {
    m0 += v[i].params[ParamId::mass_kg] - nominal[ParamId::mass_kg];
    m1 += v[i].params[ParamId::stiffness_npm] - nominal[ParamId::stiffness_npm];
  }
  const double n = static_cast<double>(o.variants);
  m0 /= n, m1 /= n;
  double c00 = 0, c11 = 0, c01 = 0;
  for (std::size_t i = 1; i < v.size(); ++i) {
    const double d0 = v[i].params[ParamId::mass_kg] - nominal[ParamId::mass_kg] - m0;
    const double d1 = v[i].params[ParamId::stiffness_npm] - nominal[ParamId::stiffness_npm] - m1;
    c00 += d0 * d0 / n, c11 += d1 * d1 / n, c01 += d0 * d1 / n;
  }
  EXPECT_NEAR(std::sqrt(c00), 0.05, 0.005);
  EXPECT_NEAR(std::sqrt(c11), 500.0, 50.0);
  EXPECT_NEAR(c01 / std::sqrt(c00 * c11), 0.6, 0.06);
}

TEST(Robust, DrawsAreClampedToThePhysicalBounds) {
  RobustOptions o;
  o.variants = 200;
  o.sigma_scale = 50.0;  // absurdly wide: clamping must keep every plant physical
  const auto nominal = plant::simulated_rig_params();
  const auto& info = plant::param_info(ParamId::mass_kg);
  for (const auto& v : draw_variants(nominal, two_parameter_uncertainty(), o)) {
    EXPECT_GE(v.params[ParamId::mass_kg], info.lower);
    EXPECT_LE(v.params[ParamId::mass_kg], info.upper);
    std::string why;
    EXPECT_TRUE(plant::is_valid(v.params, &why)) << why;
  }
}

TEST(Robust, SingularCovarianceStillDraws) {
  PlantUncertainty u = two_parameter_uncertainty();
  u.covariance << 0.0025, 25.0, 25.0, 250000.0;  // correlation exactly 1: not positive definite
  RobustOptions o;
  o.variants = 3;
  const auto v = draw_variants(plant::simulated_rig_params(), u, o);
  ASSERT_EQ(v.size(), 4u);
  for (const auto& x : v) EXPECT_TRUE(std::isfinite(x.params[ParamId::stiffness_npm]));
}

TEST(Robust, BadInputIsRefused) {
  RobustOptions o;
  o.variants = 2;
  PlantUncertainty u = two_parameter_uncertainty();
  u.covariance(0, 1) = 1.0;  // not symmetric
  EXPECT_THROW(draw_variants(plant::simulated_rig_params(), u, o), InputError);
  o.payloads_kg.clear();
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("payloads_kg"), std::string::npos);
  const auto rel = PlantUncertainty::relative(plant::simulated_rig_params(), 0.1);
  EXPECT_TRUE(rel.IsValid(&why)) << why;
  EXPECT_FALSE(rel.ids.empty());
}

}  // namespace
}  // namespace pneuforce::tune
