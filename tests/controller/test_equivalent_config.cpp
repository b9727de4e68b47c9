// The [equivalent] table of a controller file: exact round trips with the plant embedded, the
// plant named by a file relative to the controller file, and refusals naming file and key.
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {
namespace {

using plant::ParamId;

std::string refusal(const std::string& text, const std::string& source = "bad.toml") {
  try {
    parse_controller_config(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / ("pneuforce_eq_" + name);
  std::filesystem::create_directories(dir);
  return dir;
}

void write(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

TEST(EquivalentConfig, EveryKindRoundTripsWithTheEmbeddedPlantExactly) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.8, 1.25);
  for (const char* name : {"pi", "smc", "smfc"}) {
    for (int trial = 0; trial < 10; ++trial) {
      ControllerConfig c = builtin_controller_config(name);
      EquivalentControlConfig& e = equivalent_of(c);
      e.enabled = trial % 2 == 0;
      for (ParamId id : {ParamId::mass_kg, ParamId::viscous_nspm, ParamId::coulomb_n, ParamId::c_fill1, ParamId::c_exh2,
                         ParamId::critical_ratio, ParamId::stiffness_npm})
        e.plant[id] *= u(rng);
      e.plant[ParamId::valve_lag_s] = 0.001 * u(rng);
      e.plant[ParamId::polytropic_n] = 1.0 + 0.3 * (u(rng) - 0.8);
      e.gain = u(rng);
      e.preview_s = 0.01 * (u(rng) - 0.8);
      e.friction_share = u(rng) - 0.5;
      e.deadband_share = u(rng);
      e.damping_per_s = 40.0 * (u(rng) - 0.8);
      e.damping_washout_hz = 10.0 * u(rng);
      e.deadband_inverse = trial % 4 < 2 ? DeadbandInverse::total : DeadbandInverse::equivalent;
      const SwitchingMode mode = trial % 3 == 0 ? SwitchingMode::sign : SwitchingMode::boundary_layer;
      if (c.kind == ControllerKind::smc) c.smc.switching = mode;
      if (c.kind == ControllerKind::smfc) c.smfc.switching = mode;
      std::string why;
      ASSERT_TRUE(c.IsValid(&why)) << why;
      const std::string text = controller_config_to_toml(c);
      EXPECT_EQ(parse_controller_config(text, "rt.toml"), c) << text;
    }
  }
}

TEST(EquivalentConfig, OmittedKeysTakeTheDefaultsAndThePlantStartsFromTheSimulatedRig) {
  const auto c = parse_controller_config(
      "kind = \"smfc\"\n[equivalent]\nenabled = true\npreview_s = 0.002\n[equivalent.plant]\nmass_kg = 0.7\n"
      "[smfc]\nswitching = \"sign\"\n",
      "x.toml");
  EXPECT_TRUE(c.smfc.equivalent.enabled);
  EXPECT_EQ(c.smfc.equivalent.preview_s, 0.002);
  EXPECT_EQ(c.smfc.equivalent.gain, 1.0);
  EXPECT_EQ(c.smfc.switching, SwitchingMode::sign);
  plant::Params expected = plant::simulated_rig_params();
  expected[ParamId::mass_kg] = 0.7;
  EXPECT_EQ(c.smfc.equivalent.plant.values, expected.values);
  const auto pi = parse_controller_config("kind = \"pi\"\n", "y.toml");
  EXPECT_FALSE(pi.pi.equivalent.enabled);
  EXPECT_EQ(pi.pi.equivalent, EquivalentControlConfig{});
}

TEST(EquivalentConfig, PlantFileIsReadRelativeToTheControllerFile) {
  const auto dir = temp_dir("relative");
  std::filesystem::create_directories(dir / "plants");
  write(dir / "plants" / "rig.toml", "[plant]\nmass_kg = 0.9\nc_fill1 = 1.4e-8\n");
  write(dir / "ctl.toml", "kind = \"pi\"\n[equivalent]\nenabled = true\nplant = \"plants/rig.toml\"\n");
  const ControllerConfig c = load_controller_config((dir / "ctl.toml").string());
  plant::Params expected = plant::simulated_rig_params();
  expected[ParamId::mass_kg] = 0.9;
  expected[ParamId::c_fill1] = 1.4e-8;
  EXPECT_EQ(c.pi.equivalent.plant.values, expected.values);
  // Saving embeds it: the saved file stands alone.
  const std::string saved = controller_config_to_toml(c);
  EXPECT_NE(saved.find("[equivalent.plant]"), std::string::npos);
  EXPECT_EQ(parse_controller_config(saved, "elsewhere/saved.toml"), c);
}

TEST(EquivalentConfig, BadPlantsAreRefusedWithFileAndKey) {
  const auto dir = temp_dir("refusals");
  const std::string ctl = (dir / "ctl.toml").string();
  auto load_refusal = [&](const std::string& text) {
    write(ctl, text);
    try {
      load_controller_config(ctl);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  // Missing plant file: the controller file, the key and the plant file's name.
  std::string why = load_refusal("kind = \"smc\"\n[equivalent]\nplant = \"nowhere.toml\"\n");
  EXPECT_NE(why.find(ctl + ":3:"), std::string::npos) << why;
  EXPECT_NE(why.find("key 'equivalent.plant'"), std::string::npos) << why;
  EXPECT_NE(why.find("nowhere.toml"), std::string::npos) << why;
  // A plant file with a zero conductance: no inverse.
  write(dir / "zero.toml", "[plant]\nc_exh1 = 0.0\n");
  why = load_refusal("kind = \"smc\"\n[equivalent]\nplant = \"zero.toml\"\n");
  EXPECT_NE(why.find("key 'equivalent.plant'"), std::string::npos) << why;
  EXPECT_NE(why.find("c_exh1"), std::string::npos) << why;
  // A plant file that is itself invalid: its own file and key are in the message.
  write(dir / "geometry.toml", "[plant]\nrod_m = 0.05\n");
  why = load_refusal("kind = \"smfc\"\n[equivalent]\nplant = \"geometry.toml\"\n");
  EXPECT_NE(why.find("geometry.toml"), std::string::npos) << why;
  EXPECT_NE(why.find("rod_m"), std::string::npos) << why;
  // Neither a table nor a file name.
  why = refusal("kind = \"pi\"\n[equivalent]\nplant = 3\n");
  EXPECT_NE(why.find("bad.toml:3:"), std::string::npos) << why;
  EXPECT_NE(why.find("key 'equivalent.plant'"), std::string::npos) << why;
}

TEST(EquivalentConfig, BadKeysAndValuesAreRefusedWithPositionAndKey) {
  struct Case {
    std::string text, where, key;
  } cases[] = {
      {"kind = \"pi\"\n[equivalent]\nenable = true\n", "bad.toml:3:", "equivalent.enable"},
      {"kind = \"pi\"\n[equivalent]\ngain = 1.6\n", "bad.toml:3:", "equivalent.gain"},
      {"kind = \"smc\"\n[equivalent]\npreview_s = 0.2\n", "bad.toml:3:", "equivalent.preview_s"},
      {"kind = \"smc\"\n[equivalent]\nfriction_share = -0.1\n", "bad.toml:3:", "equivalent.friction_share"},
      {"kind = \"smfc\"\n[equivalent]\ndeadband_share = \"x\"\n", "bad.toml:3:", "equivalent.deadband_share"},
      {"kind = \"smfc\"\n[equivalent.plant]\nbogus_m = 1.0\n", "bad.toml:3:", "equivalent.plant.bogus_m"},
      {"kind = \"smfc\"\n[equivalent.plant]\nc_fill2 = 0.0\n", "bad.toml:3:", "equivalent.plant.c_fill2"},
      {"kind = \"pi\"\n[equivalent.plant]\nrod_m = 0.04\n", "bad.toml:3:", "equivalent.plant.rod_m"},
      {"kind = \"pi\"\n[equivalent.plant]\nbore_m = -1.0\n", "bad.toml:3:", "equivalent.plant.bore_m"},
      {"kind = \"smc\"\n[smc]\nswitching = \"smooth\"\n", "bad.toml:3:", "smc.switching"},
      {"kind = \"pi\"\n[equivalent]\ndeadband_inverse = \"feedback\"\n", "bad.toml:3:", "equivalent.deadband_inverse"},
      {"kind = \"pi\"\n[equivalent]\ndeadband_inverse = 1\n", "bad.toml:3:", "equivalent.deadband_inverse"},
      {"kind = \"smc\"\n[equivalent]\ndamping_per_s = -1.0\n", "bad.toml:3:", "equivalent.damping_per_s"},
      {"kind = \"smfc\"\n[equivalent]\ndamping_washout_hz = 0.0\n", "bad.toml:3:", "equivalent.damping_washout_hz"},
  };
  for (const Case& c : cases) {
    const std::string why = refusal(c.text);
    EXPECT_NE(why.find(c.where), std::string::npos) << c.text << " -> " << why;
    EXPECT_NE(why.find("key '" + c.key + "'"), std::string::npos) << c.text << " -> " << why;
  }
}

}  // namespace
}  // namespace pneuforce::controller
