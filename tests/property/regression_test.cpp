// Minimal reproducers of faults the property tests and fuzzers found, kept so that they stay
// fixed (docs/reliability.md, "Findings").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/force_filter.hpp"
#include "pneuforce/controller/mamdani.hpp"
#include "pneuforce/controller/smfc.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::property {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Found by ControllerProperty: one NaN force sample made the filter, the integral and so every
// later command NaN, for PI, SMC and SMFC alike. A non-finite sample is now held.
TEST(Regression, ANonFiniteForceSampleIsHeldAndTheCommandsStayFinite) {
  for (const char* name : {"pi", "smc", "smfc"}) {
    const auto ctl = controller::make_controller(controller::builtin_controller_config(name));
    const auto twin = ctl->clone();
    ctl->reset({0.0, 100.0, 3e5, 3e5, 0.05}, {120.0});
    twin->reset({0.0, 100.0, 3e5, 3e5, 0.05}, {120.0});
    ctl->step({1e-3, 100.0, 3e5, 3e5, 0.05}, {120.0});
    twin->step({1e-3, 100.0, 3e5, 3e5, 0.05}, {120.0});
    for (double bad : {kNaN, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()}) {
      const controller::Command u = ctl->step({2e-3, bad, 3e5, 3e5, 0.05}, {120.0});
      EXPECT_TRUE(std::isfinite(u.u1) && std::isfinite(u.u2)) << name << " after " << bad;
    }
    // Holding a sample is what a repeated last sample does: the filtered force is unchanged.
    for (int k = 0; k < 3; ++k) twin->step({2e-3, ctl->internals().f_filt, 3e5, 3e5, 0.05}, {120.0});
    EXPECT_DOUBLE_EQ(ctl->internals().f_filt, twin->internals().f_filt) << name;
  }
}

TEST(Regression, ForceSignalsIgnoreANonFiniteSampleButFollowTheNextOne) {
  controller::ForceSignals signals(50.0, 1e-3);
  signals.reset(10.0, 10.0);
  signals.update(10.0, 10.0);
  signals.update(kNaN, 10.0);
  EXPECT_DOUBLE_EQ(signals.filtered(), 10.0);
  EXPECT_TRUE(std::isfinite(signals.integral_error()));
  signals.update(20.0, 10.0);
  EXPECT_GT(signals.filtered(), 10.0);
}

// Found by fuzz_rig_config (fuzz/regressions/rig_config/toml_error_quotes_a_newline.toml):
// toml++ quotes the text it saw, newline included ("expected 'true', saw 'tru\n'"), which split
// the one-line InputError. located() now escapes control characters.
TEST(Regression, ATomlSyntaxErrorThatQuotesANewlineStaysOneLine) {
  for (const char* text : {"mass_kg = tru\n\n", "mass_kg = \"a\x01b\n", "\"odd\\nkey\" = 1\n"}) {
    try {
      plant::params_from_toml_string(text, "fuzz.toml", plant::reference_params());
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_EQ(message.find('\x01'), std::string::npos) << message;
      EXPECT_EQ(message.rfind("fuzz.toml:1:", 0), 0u) << message;
    }
  }
}

TEST(Regression, LocatedEscapesControlCharactersAndKeepsTheRest) {
  EXPECT_EQ(located("f.log", 3, 4, "saw 'a\r\nb\tc\x7f' \xc3\xa9"), "f.log:3:4: saw 'a\\r\\nb\\tc\\x7f' \xc3\xa9");
}

// Found by fuzz_fuzzy_export (fuzz/regressions/fuzzy_export/denormal_input_scale.bin): a
// denormal input_scale passed IsValid, 1/input_scale was infinite, and the tuner gave the range
// midpoint at input 0 (0 * inf = NaN) instead of the Zero set's gain.
TEST(Regression, AnInputScaleTooSmallToInvertIsRefused) {
  controller::FuzzySystemConfig c;
  c.input_scale = 3.48092189549943e-310;
  std::string why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("input_scale"), std::string::npos) << why;
  c.input_scale = 1e-300;  // small but invertible: still a valid scale
  EXPECT_TRUE(c.IsValid(&why)) << why;
}

// Found by fuzz_fuzzy_export (fuzz/regressions/fuzzy_export/breakpoint_gap_too_narrow_to_invert.bin):
// in_b2 - in_b1 = 2.6e-309 passed IsValid, the engine's inverse edge width was inf, memberships
// came out inf and the tuner returned the range midpoint at z = b1 instead of Small's centroid.
TEST(Regression, BreakpointsTooCloseToInvertAreRefusedByTheConfigAndTheEngine) {
  controller::FuzzySystemConfig c{4.456150265998915e+102,
                                  1.7742646236325652e-307,
                                  1.8000499847532867e-307,
                                  0.33306884765625,
                                  0.6666666666666666,
                                  15.0,
                                  96.0};
  std::string why;
  EXPECT_FALSE(c.IsValid(&why));
  EXPECT_NE(why.find("in_b2"), std::string::npos) << why;
  const controller::fuzzy::Trapezoid sets[1] = {controller::fuzzy::Trapezoid::triangle(0.0, 1e-310, 1.0)};
  const controller::fuzzy::Rule rules[1] = {{0, 0}};
  controller::fuzzy::MamdaniSiso m;
  EXPECT_FALSE(m.configure(sets, sets, rules, {0.0, 1.0}, {0.0, 1.0}, &why));
  c.in_b1 = 1e-300;  // tiny but invertible gaps stay valid
  c.in_b2 = 2e-300;
  EXPECT_TRUE(c.IsValid(&why)) << why;
}

}  // namespace
}  // namespace pneuforce::property
