// Plant parameters: the spec's table, TOML overrides, every malformed file refused with the
// key (and position) named, and an exact round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::plant {
namespace {

using P = ParamId;

std::string refusal(const std::string& text) {
  try {
    params_from_toml_string(text, "plant.toml", reference_params());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Params, ReferenceRigIsTheSpecTable) {
  const Params p = reference_params();
  EXPECT_DOUBLE_EQ(p[P::bore_m], 0.032);
  EXPECT_DOUBLE_EQ(p[P::rod_m], 0.012);
  EXPECT_DOUBLE_EQ(p[P::stroke_m], 0.100);
  EXPECT_DOUBLE_EQ(p[P::supply_pa], 6.0e5);
  EXPECT_DOUBLE_EQ(p[P::polytropic_n], 1.2);
  EXPECT_DOUBLE_EQ(p[P::static_n], 25.0);
  EXPECT_DOUBLE_EQ(p[P::c_exh2], 1.5e-8);
  EXPECT_DOUBLE_EQ(p[P::critical_ratio], 0.30);
  EXPECT_DOUBLE_EQ(p[P::valve_lag_s], 0.0);
  const Params rig = simulated_rig_params();
  EXPECT_DOUBLE_EQ(rig[P::valve_deadband], 0.02);
  EXPECT_DOUBLE_EQ(rig[P::valve_lag_s], 0.003);
  EXPECT_EQ(param_info(P::polytropic_n).lower, 1.0);
  EXPECT_EQ(param_info(P::polytropic_n).upper, 1.4);
  EXPECT_EQ(param_info(P::critical_ratio).upper, 0.528);
  for (const ParamInfo& row : param_table()) {
    EXPECT_EQ(find_param(row.name), row.id) << row.name;
    EXPECT_LE(row.lower, row.reference) << row.name;
    EXPECT_GE(row.upper, row.reference) << row.name;
  }
  std::string why;
  EXPECT_TRUE(is_valid(p, &why)) << why;
}

TEST(Params, TomlOverridesNamedParameters) {
  const Params p =
      params_from_toml_string("[plant]\nmass_kg = 1.5\nstiffness_npm = 20000\n", "t.toml", reference_params());
  EXPECT_DOUBLE_EQ(p[P::mass_kg], 1.5);
  EXPECT_DOUBLE_EQ(p[P::stiffness_npm], 2.0e4);
  EXPECT_DOUBLE_EQ(p[P::bore_m], 0.032);  // untouched
  const Params flat = params_from_toml_string("payload_kg = 3.0\n", "t.toml", reference_params());
  EXPECT_DOUBLE_EQ(flat[P::payload_kg], 3.0);
}

TEST(Params, MalformedFilesAreRefusedWithTheKeyNamed) {
  const std::string unknown = refusal("[plant]\nmass_kg = 1.0\nmas_kg = 2.0\n");
  EXPECT_NE(unknown.find("mas_kg"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("plant.toml:3"), std::string::npos) << unknown;

  const std::string negative_mass = refusal("[plant]\nmass_kg = -0.6\n");
  EXPECT_NE(negative_mass.find("mass_kg"), std::string::npos) << negative_mass;
  EXPECT_NE(negative_mass.find("plant.toml:2"), std::string::npos) << negative_mass;

  for (const char* stroke : {"0.0", "-0.1"}) {
    const std::string bad = refusal(std::string("[plant]\nstroke_m = ") + stroke + "\n");
    EXPECT_NE(bad.find("stroke_m"), std::string::npos) << bad;
  }
  for (const char* b : {"0.0", "1.0", "1.5", "-0.2"}) {
    const std::string bad = refusal(std::string("[plant]\ncritical_ratio = ") + b + "\n");
    EXPECT_NE(bad.find("critical_ratio"), std::string::npos) << b << ": " << bad;
  }
  const std::string wrong_type = refusal("[plant]\nbore_m = \"32 mm\"\n");
  EXPECT_NE(wrong_type.find("bore_m"), std::string::npos) << wrong_type;
  EXPECT_NE(wrong_type.find("number"), std::string::npos) << wrong_type;

  const std::string syntax = refusal("[plant]\nmass_kg = = 1\n");
  EXPECT_NE(syntax.find("plant.toml:2"), std::string::npos) << syntax;

  // Every refusal is one line.
  for (const std::string& m : {unknown, negative_mass, wrong_type, syntax}) {
    EXPECT_FALSE(m.empty());
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

TEST(Params, MissingFileIsRefusedWithItsName) {
  try {
    load_params_toml("/nonexistent/plant.toml", reference_params());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/plant.toml"), std::string::npos) << e.what();
  }
}

TEST(Params, TomlRoundTripsExactly) {
  NormalSource rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Params p = trial == 0 ? reference_params() : simulated_rig_params();
    if (trial > 1) {
      // Values with all 17 significant digits in play.
      for (const ParamInfo& row : param_table())
        p[row.id] =
            row.reference * (1.0 + 0.1 * (rng.uniform() - 0.5)) + (row.reference == 0.0 ? rng.uniform() * 1e-3 : 0.0);
      p[P::critical_ratio] = 0.1 + 0.4 * rng.uniform();
      p[P::valve_deadband] = 0.05 * rng.uniform();
    }
    std::string why;
    ASSERT_TRUE(is_valid(p, &why)) << why;
    const std::string text = params_to_toml(p);
    const Params back = params_from_toml_string(text, "roundtrip.toml", Params{});
    for (const ParamInfo& row : param_table()) EXPECT_EQ(back[row.id], p[row.id]) << row.name << " in\n" << text;
    EXPECT_EQ(params_to_toml(back), text);
  }
}

}  // namespace
}  // namespace pneuforce::plant
