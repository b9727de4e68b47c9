// pneuforce tune's options from the command line's choices: one yardstick and the validation set
// by default, flags over the configuration file, bad choices refused with the option's name.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/presets.hpp"
#include "pneuforce/workflow/tune.hpp"

namespace pneuforce::workflow {
namespace {

TEST(TuneOptions, DefaultsAreOneYardstickAndTheValidationSet) {
  const tune::TuneOptions t = tune_options(TuneChoices{});
  EXPECT_EQ(t.yardstick, tune::Yardstick::reference);
  EXPECT_EQ(t.objective.reference.kind, controller::ControllerKind::smfc);
  EXPECT_TRUE(t.objective.reference.smfc.equivalent.enabled) << "the yardstick has the same model terms";
  EXPECT_EQ(t.validation.size(), tune::default_validation_scenarios().size());
  EXPECT_EQ(t.holdout.size(), tune::default_holdout_scenarios().size());
  EXPECT_TRUE(t.start.smfc.equivalent.enabled);
  EXPECT_EQ(t.objective.rig, tune::RigMode::model);
  EXPECT_EQ(t.restarts, kRestarts);
  EXPECT_GT(kRestarts, 1);  // a single search's basin depends on its noise seed (docs/tuning.md)
}

TEST(TuneOptions, FlagsChooseAndNoneClears) {
  TuneChoices c;
  c.controller = "pi";
  c.yardstick = "start";
  c.validation = {"none"};
  c.holdout = {"sine-2hz-p1"};
  c.noise = true;
  c.budget = 50;
  c.restarts = 1;
  c.noise_draws = 3;
  const tune::TuneOptions t = tune_options(c);
  EXPECT_EQ(t.start.kind, controller::ControllerKind::pi);
  EXPECT_EQ(t.yardstick, tune::Yardstick::start);
  EXPECT_TRUE(t.validation.empty());
  ASSERT_EQ(t.holdout.size(), 1u);
  EXPECT_EQ(t.holdout[0].payload_kg, 1.0);
  EXPECT_EQ(t.objective.rig, tune::RigMode::noisy);
  EXPECT_EQ(t.budget, 50);
  EXPECT_EQ(t.restarts, 1);
  EXPECT_EQ(t.objective.noise_draws, 3);
}

TEST(TuneOptions, BadChoicesNameTheOption) {
  auto refused = [](TuneChoices c) -> std::string {
    try {
      tune_options(c);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  TuneChoices c;
  c.validation = {"no-such-shape"};
  EXPECT_NE(refused(c).find("--validation"), std::string::npos) << refused(c);
  c = TuneChoices{};
  c.budget = 2;  // fewer evaluations than the default restarts
  EXPECT_NE(refused(c).find("budget"), std::string::npos) << refused(c);
  c = TuneChoices{};
  c.noise = c.ideal = true;
  EXPECT_NE(refused(c).find("--noise and --ideal"), std::string::npos);
  c = TuneChoices{};
  c.noise_draws = 2;  // without noise every draw is the same episode
  EXPECT_NE(refused(c).find("--noise-draws"), std::string::npos) << refused(c);
  c = TuneChoices{};
  c.warm_starts = {"/nonexistent/tuned.toml"};
  EXPECT_NE(refused(c).find("/nonexistent/tuned.toml"), std::string::npos) << refused(c);
}

}  // namespace
}  // namespace pneuforce::workflow
