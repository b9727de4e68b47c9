// Controller configuration as TOML: lossless round trips, defaults, and refusals that name the
// file, line, column and key.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/factory.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {
namespace {

ControllerConfig round_trip(const ControllerConfig& c) {
  return parse_controller_config(controller_config_to_toml(c), "round-trip.toml");
}

std::string refusal(const std::string& text) {
  try {
    parse_controller_config(text, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(ControllerConfig, BuiltinsRoundTripExactly) {
  for (const auto& name : builtin_controller_names()) {
    const ControllerConfig c = builtin_controller_config(name);
    EXPECT_EQ(round_trip(c), c) << name;
    EXPECT_EQ(std::string(kind_name(round_trip(c).kind)), name);
  }
}

TEST(ControllerConfig, HandSetDefaultSmfcIsUniform) {
  const SmfcConfig c = builtin_controller_config("smfc").smfc;
  EXPECT_EQ(c, default_smfc_config());
  for (const FuzzySystemConfig* f : {&c.c1, &c.valve[0].alpha1, &c.valve[0].alpha2, &c.valve[0].lambda}) {
    EXPECT_EQ(f->in_b1, 1.0 / 3.0);
    EXPECT_EQ(f->out_b2, 2.0 / 3.0);
    EXPECT_LT(f->gain_min, f->gain_max);
  }
  EXPECT_TRUE(c.share_valve_tuners);
  EXPECT_EQ(c.valve[0].beta.mode, BetaMode::ratio);
  EXPECT_EQ(c.valve[0].beta.ratio1, -1.0);  // beta = -alpha
  EXPECT_FALSE(c.friction.enabled);
  std::string why;
  EXPECT_TRUE(c.IsValid(&why)) << why;
  EXPECT_TRUE(default_smc_config().IsValid(&why)) << why;
}

// Finding F5 (docs/reliability.md): periods outside [1e-6, 1] s overflowed the discrete
// integrals and the command turned NaN; every controller's own IsValid refuses them too, so a
// configuration built in code cannot bring them back.
TEST(ControllerConfig, EveryKindRefusesAPeriodNoLoopRunsAt) {
  for (double period_s : {1e308, 2.0, 1e-9, -1e-3, std::nan("")}) {
    ControllerConfig c = builtin_controller_config("smfc");
    c.pi.period_s = c.smc.period_s = c.smfc.period_s = period_s;
    std::string why;
    EXPECT_FALSE(c.pi.IsValid(&why)) << period_s;
    EXPECT_NE(why.find("period_s"), std::string::npos) << why;
    EXPECT_FALSE(c.smc.IsValid(&why)) << period_s;
    EXPECT_FALSE(c.smfc.IsValid(&why)) << period_s;
    EXPECT_NE(why.find("period_s"), std::string::npos) << why;
  }
  for (double period_s : {1e-6, 1e-3, 1.0}) {
    ControllerConfig c = builtin_controller_config("smfc");
    c.pi.period_s = c.smc.period_s = c.smfc.period_s = period_s;
    std::string why;
    EXPECT_TRUE(c.pi.IsValid(&why) && c.smc.IsValid(&why) && c.smfc.IsValid(&why)) << period_s << ": " << why;
  }
}

TEST(ControllerConfig, RandomConfigurationsRoundTripExactly) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto fuzzy = [&] {
    FuzzySystemConfig f;
    f.input_scale = std::exp(10.0 * u(rng) - 5.0);
    f.in_b1 = 0.5 * u(rng) + 1e-3;
    f.in_b2 = f.in_b1 + (1.0 - f.in_b1) * (0.999 * u(rng) + 1e-4);
    f.out_b1 = 0.3 * u(rng) + 1e-6;
    f.out_b2 = 0.4 + 0.5 * u(rng);
    f.gain_min = u(rng) / 7.0;
    f.gain_max = f.gain_min + u(rng) * 1e-3;
    f.input = u(rng) < 0.5 ? TunerInput::paper : TunerInput::reference_rate;
    return f;
  };
  for (int trial = 0; trial < 50; ++trial) {
    ControllerConfig c = builtin_controller_config("smfc");
    c.smfc.share_valve_tuners = trial % 2 == 0;
    c.smfc.c1 = fuzzy();
    for (auto& v : c.smfc.valve) {
      v.alpha1 = fuzzy();
      v.alpha2 = fuzzy();
      v.lambda = fuzzy();
      v.beta.mode = u(rng) < 0.5 ? BetaMode::ratio : BetaMode::fixed;
      v.beta.ratio1 = 2.0 * u(rng) - 1.0;
      v.beta.value2 = -u(rng);
    }
    if (c.smfc.share_valve_tuners) c.smfc.valve[1] = c.smfc.valve[0];
    c.smfc.eps = u(rng) * 100.0;
    if (trial % 3 == 0)
      c.smfc.rate_schedule = {.enabled = true,
                              .scale_nps = 10.0 + 1000.0 * u(rng),
                              .filter_s = 0.05 + 2.0 * u(rng),
                              .eps_at_rest = 100.0 * u(rng),
                              .eps_in_motion = 100.0 * u(rng),
                              .damping_at_rest_per_s = 60.0 * u(rng),
                              .damping_in_motion_per_s = 60.0 * u(rng)};
    c.smfc.filter_hz = c.smc.filter_hz = c.pi.filter_hz = 10.0 + 100.0 * u(rng);
    c.smfc.period_s = c.smc.period_s = c.pi.period_s = 1e-3 * (0.5 + u(rng));
    c.smfc.friction.enabled = u(rng) < 0.5;
    c.smfc.friction.gain = u(rng);
    c.smfc.friction.velocity_source = u(rng) < 0.5 ? VelocitySource::reference : VelocitySource::position;
    std::string why;
    ASSERT_TRUE(c.IsValid(&why)) << why;
    EXPECT_EQ(round_trip(c), c) << controller_config_to_toml(c);
  }
}

TEST(ControllerConfig, OmittedKeysTakeTheDefaults) {
  const auto c = parse_controller_config("kind = \"smfc\"\n[smfc.valve1.lambda]\ngain_max = 0.3\n", "x.toml");
  SmfcConfig expected;
  expected.valve[0].lambda.gain_max = expected.valve[1].lambda.gain_max = 0.3;
  EXPECT_EQ(c.smfc, expected);
  // Valve 2 with its own tuners starts from valve 1's.
  const auto d = parse_controller_config(
      "kind = \"smfc\"\n[smfc]\nshare_valve_tuners = false\n[smfc.valve1.alpha2]\ngain_max = 0.002\n"
      "[smfc.valve2.alpha2]\ninput_scale = 20\n",
      "y.toml");
  EXPECT_EQ(d.smfc.valve[1].alpha2.gain_max, 0.002);
  EXPECT_EQ(d.smfc.valve[1].alpha2.input_scale, 20.0);
  EXPECT_EQ(d.smfc.valve[0].alpha2.input_scale, 10.0);
}

TEST(ControllerConfig, ATunerOnTheReferenceRateIsReadAndWritten) {
  const auto c =
      parse_controller_config("kind = \"smfc\"\n[smfc.valve1.lambda]\ninput = \"reference_rate\"\n", "x.toml");
  EXPECT_EQ(c.smfc.valve[0].lambda.input, TunerInput::reference_rate);
  EXPECT_EQ(c.smfc.valve[1].lambda.input, TunerInput::reference_rate);
  EXPECT_EQ(c.smfc.valve[0].alpha1.input, TunerInput::paper);
  const std::string text = controller_config_to_toml(c);
  EXPECT_NE(text.find("input = \"reference_rate\""), std::string::npos) << text;
  // A file without the key (every file of before) reads as the paper's inputs.
  EXPECT_EQ(parse_controller_config("kind = \"smfc\"\n", "y.toml").smfc.c1.input, TunerInput::paper);
}

TEST(ControllerConfig, ARateScheduleIsReadAndWrittenAndOnlyWhenEnabled) {
  const auto c = parse_controller_config(
      "kind = \"smfc\"\n[smfc.rate_schedule]\nenabled = true\nscale_nps = 250\nfilter_s = 0.5\n"
      "eps_at_rest = 30\neps_in_motion = 4\ndamping_at_rest_per_s = 1\ndamping_in_motion_per_s = 35\n",
      "x.toml");
  const RateScheduleConfig& r = c.smfc.rate_schedule;
  EXPECT_TRUE(r.enabled);
  EXPECT_EQ(r.scale_nps, 250.0);
  EXPECT_EQ(r.filter_s, 0.5);
  EXPECT_EQ(r.eps_at_rest, 30.0);
  EXPECT_EQ(r.eps_in_motion, 4.0);
  EXPECT_EQ(r.damping_at_rest_per_s, 1.0);
  EXPECT_EQ(r.damping_in_motion_per_s, 35.0);
  EXPECT_EQ(parse_controller_config(controller_config_to_toml(c), "y.toml"), c);
  // Off (every controller of before): no table written, and a file without it reads as off.
  const auto plain = parse_controller_config("kind = \"smfc\"\n", "z.toml");
  EXPECT_FALSE(plain.smfc.rate_schedule.enabled);
  EXPECT_EQ(controller_config_to_toml(plain).find("rate_schedule"), std::string::npos);
  for (const auto& [text, expected] : std::vector<std::pair<std::string, std::string>>{
           {"[smfc.rate_schedule]\nfilter_s = 0\n",
            "bad.toml:3:12: key 'smfc.rate_schedule.filter_s': must lie in (0, 10] s"},
           {"[smfc.rate_schedule]\ndamping_in_motion_per_s = 2000\n",
            "key 'smfc.rate_schedule.damping_in_motion_per_s': must lie in [0, 1000] 1/s"},
           {"[smfc.rate_schedule]\neps_at_rest = -1\n",
            "key 'smfc.rate_schedule.eps_at_rest': must be a finite number >= 0"},
           {"[smfc.rate_schedule]\nscale = 3\n", "bad.toml:3:9: key 'smfc.rate_schedule.scale': unknown key"}}) {
    try {
      parse_controller_config("kind = \"smfc\"\n" + text, "bad.toml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

TEST(ControllerConfig, InvalidDocumentsAreRefusedWithKeyAndPosition) {
  struct Case {
    const char* text;
    const char* expected;
  } cases[] = {
      {"kind = \"smfc\"\n[smfc.c1]\nin_b1 = 0.7\nin_b2 = 0.6\n",
       "bad.toml:4:9: key 'smfc.c1.in_b2': must be greater than in_b1"},
      {"kind = \"smfc\"\n[smfc.c1]\nin_b1 = 0.9\n",
       "bad.toml:3:9: key 'smfc.c1.in_b1': conflicts with in_b2 (left at its default), which must be greater than "
       "in_b1"},
      {"kind = \"smfc\"\n[smfc.valve1.alpha1]\nout_b1 = 1.5\n",
       "bad.toml:3:10: key 'smfc.valve1.alpha1.out_b1': must lie in (0, 1)"},
      {"kind = \"smfc\"\n[smfc.valve1.alpha2]\nin_b1 = 0\n", "key 'smfc.valve1.alpha2.in_b1': must lie in (0, 1)"},
      {"kind = \"smfc\"\n[smfc.valve1.lambda]\ngain_min = 2\ngain_max = 1\n",
       "bad.toml:4:12: key 'smfc.valve1.lambda.gain_max': must be >= gain_min"},
      {"kind = \"smfc\"\n[smfc.c1]\ninput_scale = -1.0\n",
       "bad.toml:3:15: key 'smfc.c1.input_scale': must be a finite number > 0"},
      {"kind = \"smfc\"\n[smfc.c1]\ninput_scale = 0\n", "key 'smfc.c1.input_scale': must be a finite number > 0"},
      {"kind = \"smfc\"\n[smfc]\nespilon = 3\n", "bad.toml:3:11: key 'smfc.espilon': unknown key"},
      {"kind = \"smfc\"\n[smfc.c1]\ngain_max = \"big\"\n", "bad.toml:3:12: key 'smfc.c1.gain_max': expected a number"},
      {"kind = \"smfc\"\n[smfc]\nshare_valve_tuners = 1\n", "key 'smfc.share_valve_tuners': expected true or false"},
      {"kind = \"smfc\"\n[smfc.valve2.alpha1]\ngain_max = 1\n",
       "key 'smfc.valve2': given while share_valve_tuners = true"},
      {"kind = \"smfc\"\n[smfc.valve1.beta]\nmode = \"mirror\"\n",
       "key 'smfc.valve1.beta.mode': expected \"ratio\" or \"fixed\""},
      {"kind = \"smfc\"\n[smfc.valve1.beta]\nratio1 = -2\n", "key 'smfc.valve1.beta.ratio1': must lie in [-1, 1]"},
      {"kind = \"smfc\"\n[smfc.valve1.lambda]\ninput = \"error\"\n",
       "bad.toml:3:9: key 'smfc.valve1.lambda.input': expected \"paper\" or \"reference_rate\", got \"error\""},
      {"kind = \"smc\"\n[smc.beta]\nmode = \"fixed\"\nvalue1 = 0.1\n",
       "key 'smc.beta.value1': must be a finite number <= 0"},
      {"kind = \"smc\"\n[smc]\nlambda = -0.1\n", "bad.toml:3:10: key 'smc.lambda': must be a finite number >= 0"},
      {"kind = \"smc\"\n[friction]\nvelocity_source = \"radar\"\n", "key 'friction.velocity_source'"},
      {"kind = \"smc\"\n[friction]\nstiffness_npm = 0\n", "key 'friction.stiffness_npm': must be a finite number > 0"},
      {"kind = \"pi\"\n[pi]\nkp = -1\n", "bad.toml:3:6: key 'pi.kp'"},
      {"kind = \"pi\"\n[friction]\nenabled = true\n", "key 'friction': unknown key"},
      {"kind = \"fuzzy\"\n", "bad.toml:1:8: key 'kind': expected \"pi\", \"smc\" or \"smfc\""},
      {"[smc]\nc1 = 3\n", "key 'kind': is required"},
      {"kind = \"smc\"\nperiod_s = -0.001\n", "key 'period_s': must be a number of seconds in [1e-06, 1]"},
      // Finding F5: a period this long overflowed the error integral and the command turned NaN.
      {"kind = \"pi\"\nperiod_s = 1e308\n", "bad.toml:2:12: key 'period_s': must be a number of seconds in [1e-06, 1]"},
      {"kind = \"smfc\"\nperiod_s = 2.0\n", "key 'period_s': must be a number of seconds in [1e-06, 1]"},
      {"kind = \"smfc\"\nperiod_s = 1e-9\n", "key 'period_s': must be a number of seconds in [1e-06, 1]"},
      {"kind = \"smc\"\n[smc\n", "bad.toml:2:"},
  };
  for (const auto& c : cases) {
    const std::string what = refusal(c.text);
    EXPECT_NE(what.find(c.expected), std::string::npos) << "got: " << what << "\nexpected: " << c.expected;
  }
}

TEST(ControllerConfig, FactoryTakesNamesAndFiles) {
  for (const auto& name : {"pi", "smc", "smfc"}) EXPECT_EQ(make_controller(std::string(name))->kind(), name);
  const std::string path = ::testing::TempDir() + "/controller_config_test.toml";
  ControllerConfig c = builtin_controller_config("smc");
  c.smc.c1 = 12.5;
  std::ofstream(path) << controller_config_to_toml(c);
  EXPECT_EQ(load_controller_config(path), c);
  EXPECT_EQ(make_controller(path)->kind(), "smc");
  EXPECT_THROW(make_controller(std::string("nonsense")), InputError);
  EXPECT_THROW(make_controller(::testing::TempDir() + "/does-not-exist.toml"), InputError);
  std::remove(path.c_str());
}

TEST(ControllerConfig, ExactDoubleIsShortestAndExact) {
  EXPECT_EQ(exact_double(1.0), "1.0");
  EXPECT_EQ(exact_double(0.1), "0.1");
  EXPECT_EQ(exact_double(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(std::stod(exact_double(1e-300 / 3.0)), 1e-300 / 3.0);
  EXPECT_EQ(exact_double(-2e20), "-2e+20");
}

}  // namespace
}  // namespace pneuforce::controller

namespace pneuforce::controller {
namespace {

// The commented example of docs/controller.md is a valid document and is the hand-set default.
TEST(ControllerConfig, DocumentedExampleIsTheHandSetDefault) {
  std::ifstream doc(std::string(PNEUFORCE_SOURCE_DIR) + "/docs/controller.md");
  ASSERT_TRUE(doc) << "docs/controller.md not found";
  std::stringstream text;
  text << doc.rdbuf();
  const std::string md = text.str();
  // The full example is the first TOML block of "Configuration (TOML)"; the sections before it
  // show fragments.
  const auto section = md.find("## Configuration (TOML)");
  ASSERT_NE(section, std::string::npos);
  const auto start = md.find("```toml\n", section);
  ASSERT_NE(start, std::string::npos);
  const auto body = start + 8;
  const auto end = md.find("```", body);
  const ControllerConfig c = parse_controller_config(md.substr(body, end - body), "docs/controller.md");
  EXPECT_EQ(c.kind, ControllerKind::smfc);
  EXPECT_EQ(c.smfc, default_smfc_config());
  // The rate schedule's fragment ("Rate schedule") reads as the values it documents.
  const auto fragment = md.find("```toml\n[smfc.rate_schedule]");
  ASSERT_NE(fragment, std::string::npos);
  const auto fragment_end = md.find("```", fragment + 8);
  const ControllerConfig r = parse_controller_config(
      "kind = \"smfc\"\n" + md.substr(fragment + 8, fragment_end - fragment - 8), "docs/controller.md");
  EXPECT_TRUE(r.smfc.rate_schedule.enabled);
  EXPECT_EQ(r.smfc.rate_schedule.eps_at_rest, 15.0);
  EXPECT_EQ(r.smfc.rate_schedule.damping_in_motion_per_s, 25.0);
}

}  // namespace
}  // namespace pneuforce::controller
