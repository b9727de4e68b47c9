#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/config.hpp"

namespace pneuforce::identify {
namespace {

using plant::ParamId;

const ParameterConfig& param(const IdentifyOptions& o, ParamId id) { return o.parameters[static_cast<int>(id)]; }

TEST(IdentifyOptions, DefaultsFreeTheSpecsSetAndAreValid) {
  IdentifyOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  EXPECT_EQ(o.free_count(), 13);
  EXPECT_TRUE(param(o, ParamId::c_fill1).free);
  EXPECT_EQ(param(o, ParamId::c_fill1).scale, Scale::log);
  EXPECT_FALSE(param(o, ParamId::valve_lag_s).free);
  EXPECT_DOUBLE_EQ(param(o, ParamId::valve_deadband).start, 0.02);
  EXPECT_DOUBLE_EQ(param(o, ParamId::contact_m).upper, 0.1);  // inside the stroke
}

TEST(IdentifyOptions, RefusesWhatCannotBeFitted) {
  std::string why;
  IdentifyOptions o;
  o.parameters[static_cast<int>(ParamId::payload_kg)].free = true;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("payload_kg"), std::string::npos);

  o = IdentifyOptions{};
  o.parameters[static_cast<int>(ParamId::mass_kg)].start = 30.0;  // above its bound
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("mass_kg"), std::string::npos);

  o = IdentifyOptions{};
  for (auto& c : o.parameters) c.free = false;
  EXPECT_FALSE(o.IsValid(&why));

  o = IdentifyOptions{};
  for (ParamId id :
       {ParamId::valve_lag_s, ParamId::valve_deadband, ParamId::env_damping_nspm, ParamId::dead_volume1_m3})
    o.parameters[static_cast<int>(id)].free = true;
  EXPECT_FALSE(o.IsValid(&why)) << "17 free parameters";
  EXPECT_NE(why.find("at most 16"), std::string::npos);
}

TEST(IdentifyConfig, ReadsParametersAndSolver) {
  const IdentifyOptions o = identify_config_from_string(R"(
[parameters]
valve_lag_s = { free = true, start = 0.004, lower = 0.0005, upper = 0.02, scale = "log" }
mass_kg = 0.9            # a number fixes the parameter
[solver]
stages = "valves, joint"
max_iterations = 7
loss = "huber"
loss_scale = 2.5
segment_s = 0.1
)",
                                                        "test.toml");
  EXPECT_TRUE(param(o, ParamId::valve_lag_s).free);
  EXPECT_DOUBLE_EQ(param(o, ParamId::valve_lag_s).start, 0.004);
  EXPECT_EQ(param(o, ParamId::valve_lag_s).scale, Scale::log);
  EXPECT_FALSE(param(o, ParamId::mass_kg).free);
  EXPECT_DOUBLE_EQ(param(o, ParamId::mass_kg).start, 0.9);
  ASSERT_EQ(o.stages.size(), 2u);
  EXPECT_EQ(o.stages[0], Stage::valves);
  EXPECT_EQ(o.max_iterations, 7);
  EXPECT_EQ(o.loss, Loss::huber);
  EXPECT_DOUBLE_EQ(o.loss_scale, 2.5);
  EXPECT_DOUBLE_EQ(o.segment_s, 0.1);
}

TEST(IdentifyConfig, RoundTripsThroughItsOwnToml) {
  IdentifyOptions o;
  o.loss = Loss::cauchy;
  o.parameters[static_cast<int>(ParamId::valve_deadband)].free = true;
  o.stages = {Stage::joint};
  const IdentifyOptions back = identify_config_from_string(identify_config_to_toml(o), "round-trip");
  EXPECT_EQ(back.loss, Loss::cauchy);
  ASSERT_EQ(back.stages.size(), 1u);
  for (int i = 0; i < plant::kParamCount; ++i) {
    EXPECT_EQ(back.parameters[i].free, o.parameters[i].free) << i;
    EXPECT_EQ(back.parameters[i].start, o.parameters[i].start) << i;
    EXPECT_EQ(back.parameters[i].lower, o.parameters[i].lower) << i;
    EXPECT_EQ(back.parameters[i].upper, o.parameters[i].upper) << i;
    EXPECT_EQ(back.parameters[i].scale, o.parameters[i].scale) << i;
  }
}

std::string error_of(const std::string& text) {
  try {
    identify_config_from_string(text, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(IdentifyConfig, RefusesBadInputNamingFileLineAndKey) {
  const std::string unknown = error_of("[solver]\nmax_iterations = 3\ncolour = 1\n");
  EXPECT_EQ(unknown.rfind("bad.toml:3:", 0), 0u) << unknown;
  EXPECT_NE(unknown.find("key 'solver.colour': unknown key"), std::string::npos) << unknown;
  EXPECT_NE(error_of("[parameters]\nmass = 1\n").find("bad.toml:2"), std::string::npos);
  EXPECT_NE(error_of("[parameters]\nmass_kg = { scale = \"cubic\" }\n").find("scale"), std::string::npos);
  EXPECT_NE(error_of("[solver]\nloss = \"l1\"\n").find("solver.loss"), std::string::npos);
  EXPECT_NE(error_of("[solver]\nstages = \"mechanics, magic\"\n").find("magic"), std::string::npos);
  // A value the options refuse is put on its line too.
  const std::string e = error_of("[solver]\n\nsegment_s = -1\n");
  EXPECT_NE(e.find("bad.toml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("segment_s"), std::string::npos) << e;
}

}  // namespace
}  // namespace pneuforce::identify
