// Rig TOML files: defaults, the documented example, refusals that name file, line and key,
// the Comedi calibration maps and the clean refusal without a card.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "deploy_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/rig/comedi_backend.hpp"
#include "pneuforce/rig/rig_config.hpp"

namespace pneuforce::rig {
namespace {

std::string refusal(const std::string& text) {
  try {
    rig_config_from_string(text, "rig.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RigConfig, DefaultsAreTheSimulatedRig) {
  const RigConfig c = default_sim_rig_config();
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  EXPECT_EQ(c.backend, "sim");
  EXPECT_DOUBLE_EQ(c.period_s, 1e-3);
  EXPECT_EQ(backend_names(), (std::vector<std::string>{"sim", "comedi"}));
}

TEST(RigConfig, ReadsEverySection) {
  const RigConfig c = rig_config_from_string(testing::kComediRigToml + std::string(R"(
[valves]
u1_safe = -0.2
u2_safe = 0.1
[ramp]
in_s = 1.0
out_s = 2.0
[limits]
force_max_n = 300.0
frozen_periods = 20
)"),
                                             "card.toml");
  EXPECT_EQ(c.name, "bench-1");
  EXPECT_EQ(c.backend, "comedi");
  EXPECT_EQ(c.comedi.device, "/dev/comedi-pneuforce-test");
  EXPECT_EQ(c.comedi.f.aref, 2);  // AREF_DIFF
  EXPECT_DOUBLE_EQ(c.comedi.p1.unit_per_volt, 1e5);
  EXPECT_EQ(c.comedi.x.channel, 3);
  EXPECT_FALSE(c.comedi.ps.present);
  EXPECT_EQ(c.comedi.u2.channel, 1);
  EXPECT_DOUBLE_EQ(c.safe.u1, -0.2);
  EXPECT_DOUBLE_EQ(c.ramp_out_s, 2.0);
  EXPECT_DOUBLE_EQ(c.limits.force_max_n, 300.0);
  EXPECT_EQ(c.limits.frozen_periods, 20);
}

TEST(RigConfig, RefusalsNameFileLineAndKey) {
  std::string e = refusal("name = \"a\"\n[limits]\nforce_maximum = 3.0\n");
  EXPECT_NE(e.find("rig.toml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("limits.force_maximum"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  e = refusal("[limits]\nfrozen_periods = 2.5\n");
  EXPECT_NE(e.find("rig.toml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("limits.frozen_periods"), std::string::npos) << e;
  e = refusal("[valves]\nu1_safe = 1.5\n");
  EXPECT_NE(e.find("valves.u1_safe"), std::string::npos) << e;
  e = refusal("backend = \"comedi\"\n");
  EXPECT_NE(e.find("[comedi]"), std::string::npos) << e;
  e = refusal("[comedi]\n[comedi.f]\nunit_per_volt = 1.0\naref = \"floating\"\n");
  EXPECT_NE(e.find("comedi.f.aref"), std::string::npos) << e;
  e = refusal("[limits]\nforce_min_n = 10.0\nforce_max_n = 5.0\n");
  EXPECT_NE(e.find("force_max_n"), std::string::npos) << e;
  e = refusal("period_s = 0.5\n");
  EXPECT_NE(e.find("period_s"), std::string::npos) << e;
}

TEST(RigConfig, TheDocumentedExampleParses) {
  std::ifstream in(std::string(PNEUFORCE_SOURCE_DIR) + "/docs/rig.md");
  ASSERT_TRUE(in) << "docs/rig.md";
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const auto start = doc.find("```toml\n");
  ASSERT_NE(start, std::string::npos);
  const auto end = doc.find("```", start + 8);
  const RigConfig c = rig_config_from_string(doc.substr(start + 8, end - start - 8), "docs/rig.md");
  EXPECT_EQ(c.backend, "comedi");
  EXPECT_TRUE(c.comedi.ps.present);
}

TEST(ComediBackend, CalibrationMaps) {
  ValveChannel v;
  v.volts_at_minus1 = 0.0;
  v.volts_at_plus1 = 10.0;
  EXPECT_DOUBLE_EQ(valve_volts(v, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(valve_volts(v, 0.0), 5.0);  // a 5 V-centred proportional valve: closed
  EXPECT_DOUBLE_EQ(valve_volts(v, 0.5), 7.5);
  EXPECT_DOUBLE_EQ(valve_volts(v, 3.0), 10.0);  // clamped
  SensorChannel s;
  s.unit_per_volt = 100.0;
  s.offset = -20.0;
  EXPECT_DOUBLE_EQ(sensor_value(s, 2.5), 230.0);
}

TEST(ComediBackend, WithoutACardConfigureRefusesNamingTheDevice) {
  RigConfig c = rig_config_from_string(testing::kComediRigToml, "card.toml");
  auto backend = make_backend("comedi", c, -1.0, 0.0);
  try {
    backend->configure();
    FAIL() << "configure() should refuse without a card";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("device /dev/comedi-pneuforce-test not found"), std::string::npos) << e.what();
  }
  backend->deactivate();  // harmless on a backend that never opened
}

}  // namespace
}  // namespace pneuforce::rig
