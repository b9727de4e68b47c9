// Minimal reproducers of faults the property tests and fuzzers found, kept so that they stay
// fixed (docs/reliability.md, "Findings").
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/force_filter.hpp"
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

}  // namespace
}  // namespace pneuforce::property
