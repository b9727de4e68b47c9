// The tuning configuration file: every section read, every fault located by key.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/config.hpp"

namespace pneuforce::tune {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_tune_options(text, "tune.toml", TuneOptions{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(TuneConfig, ReadsEverySection) {
  const TuneOptions o = parse_tune_options(R"(
[search]
global = "GN_ISRES"
local = "LN_SBPLX"
budget = 300
global_fraction = 0.5
time_limit_s = 30
seed = 7

[objective]
scenarios = ["cycloid", "sine-high-p3"]
error_metric = "itae"
normalisation = "range"
reference = "smc"
error_weight = 2.0
chattering_weight = 0.5
air_weight = 0
rig = "noisy"
seed = 9
max_error_n = 250
threads = 1

[parameters]
share_valves = false
filter_hz = true
damping = false
min_gap = 0.05
[parameters.lambda]
gain_min = false
[parameters.bounds]
"eps" = [1.0, 100.0]

[robust]
variants = 4
aggregate = "worst"
payloads_kg = [0, 1.5]
sigma_scale = 2
)",
                                           "tune.toml", TuneOptions{});
  EXPECT_EQ(o.global_algorithm, "GN_ISRES");
  EXPECT_EQ(o.local_algorithm, "LN_SBPLX");
  EXPECT_EQ(o.budget, 300);
  EXPECT_EQ(o.seed, 7u);
  EXPECT_DOUBLE_EQ(o.time_limit_s, 30.0);
  ASSERT_EQ(o.objective.scenarios.size(), 2u);
  EXPECT_EQ(o.objective.scenarios[1].name, "sine-high-p3");
  EXPECT_DOUBLE_EQ(o.objective.scenarios[1].payload_kg, 3.0);
  EXPECT_EQ(o.objective.error_metric, ErrorMetric::itae);
  EXPECT_EQ(o.objective.normalisation, Normalisation::range_duration);
  EXPECT_EQ(o.objective.reference.kind, controller::ControllerKind::smc);
  EXPECT_DOUBLE_EQ(o.objective.error_weight, 2.0);
  EXPECT_EQ(o.objective.rig, RigMode::noisy);
  EXPECT_EQ(o.objective.threads, 1);
  EXPECT_FALSE(o.parameters.share_valves);
  EXPECT_TRUE(o.parameters.filter_hz);
  EXPECT_FALSE(o.parameters.damping);
  EXPECT_FALSE(o.parameters.lambda.gain_min);
  EXPECT_TRUE(o.parameters.lambda.gain_max);
  EXPECT_EQ(o.parameters.bounds.at("eps"), (std::pair{1.0, 100.0}));
  EXPECT_EQ(o.robust.variants, 4);
  EXPECT_EQ(o.robust.aggregate, Aggregate::worst);
  EXPECT_EQ(o.robust.payloads_kg, (std::vector<double>{0.0, 1.5}));
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
}

TEST(TuneConfig, KeysLeftOutKeepTheBase) {
  TuneOptions base;
  base.budget = 123;
  const TuneOptions o = parse_tune_options("[objective]\nair_weight = 0.5\n", "t.toml", base);
  EXPECT_EQ(o.budget, 123);
  EXPECT_DOUBLE_EQ(o.objective.air_weight, 0.5);
  EXPECT_EQ(o.objective.scenarios.size(), 6u);
}

TEST(TuneConfig, FaultsNameFileLineAndKey) {
  EXPECT_NE(error_of("[search]\nbudjet = 3\n").find("tune.toml:2:10: key 'search.budjet': unknown key"),
            std::string::npos)
      << error_of("[search]\nbudjet = 3\n");
  EXPECT_NE(error_of("[search]\nglobal = \"GN_MAGIC\"\n").find("key 'search.global'"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nscenarios = [\"nope\"]\n").find("key 'objective.scenarios'"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nerror_metric = \"max\"\n").find("key 'objective.error_metric'"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nchattering_weight = -1\n").find("key 'objective.chattering_weight'"),
            std::string::npos);
  EXPECT_NE(error_of("[objective]\nwhatever = 1\n").find("key 'objective.whatever': unknown key"), std::string::npos);
  EXPECT_NE(error_of("[parameters.bounds]\neps = [3, 1]\n").find("key 'parameters.bounds.eps'"), std::string::npos);
  EXPECT_NE(error_of("[parameters.c1]\nscale = true\n").find("key 'parameters.c1.scale'"), std::string::npos);
  EXPECT_NE(error_of("[robust]\npayloads_kg = [-1]\n").find("key 'robust.payloads_kg'"), std::string::npos);
  EXPECT_NE(error_of("[robust]\nvariants = 2.5\n").find("key 'robust.variants'"), std::string::npos);
  // Found by fuzz_tune_config: counts and seeds beyond their integer type were undefined casts.
  EXPECT_NE(error_of("[robust]\nvariants = 3.2e110\n")
                .find("tune.toml:2:12: key 'robust.variants': expected a whole number in [0, 2^31)"),
            std::string::npos)
      << error_of("[robust]\nvariants = 3.2e110\n");
  EXPECT_NE(error_of("[search]\nbudget = 1e300\n").find("key 'search.budget': expected a whole number in [1, 2^63)"),
            std::string::npos);
  EXPECT_NE(error_of("[search]\nseed = 1.9e19\n").find("key 'search.seed'"), std::string::npos);
  EXPECT_NE(error_of("[robust]\nseed = -1\n").find("key 'robust.seed'"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nthreads = nan\n").find("key 'objective.threads'"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nthreads = 1e10\n").find("key 'objective.threads'"), std::string::npos);
  EXPECT_NE(error_of("[search\n").find("tune.toml:1:"), std::string::npos);
}

TEST(TuneConfig, JsonRecordsTheOptions) {
  TuneOptions o;
  o.budget = 77;
  o.robust.variants = 3;
  const auto j = nlohmann::json::parse(tune_options_to_json(o));
  EXPECT_EQ(j["controller"], "smfc");
  EXPECT_EQ(j["search"]["budget"], 77);
  EXPECT_EQ(j["search"]["xtol_rel"], 1e-4);  // the rule resolved: no noise, fine steps
  EXPECT_EQ(j["search"]["polish_min_gain"], 1e-4);
  EXPECT_EQ(j["objective"]["scenarios"].size(), 6u);
  EXPECT_EQ(j["objective"]["reference"], "pi");
  EXPECT_EQ(j["robust"]["variants"], 3);
}

}  // namespace
}  // namespace pneuforce::tune

namespace pneuforce::tune {
namespace {

TEST(TuneConfig, ReadsTheSearchObjectiveAndHoldoutKeysOfTheNewSearch) {
  const TuneOptions o = parse_tune_options(R"([search]
starts = 5
design_points = 12
design_radius = 0.2
staged = false
restarts = 3
xtol_rel = 0.002
polish_min_gain = 0.005
[objective]
case_aggregate = "soft_max"
soft_max_temperature = 0.1
soft_max_mean_weight = 0.3
regret_weight = 2.0
rig = "noisy"
noise_draws = 4
[parameters]
equivalent = false
fixed_gains = true
[holdout]
scenarios = ["sine-1hz", "smooth-steps-p1.5"]
[validation]
noise_draws = 6
cases_only = true
)",
                                           "t.toml", TuneOptions{});
  EXPECT_EQ(o.starts, 5);
  EXPECT_EQ(o.design_points, 12);
  EXPECT_DOUBLE_EQ(o.design_radius, 0.2);
  EXPECT_FALSE(o.staged);
  EXPECT_EQ(o.restarts, 3);
  EXPECT_DOUBLE_EQ(o.xtol_rel, 0.002);
  EXPECT_DOUBLE_EQ(o.polish_min_gain, 0.005);
  EXPECT_EQ(o.objective.case_aggregate, CaseAggregate::soft_max);
  EXPECT_DOUBLE_EQ(o.objective.soft_max_temperature, 0.1);
  EXPECT_DOUBLE_EQ(o.objective.soft_max_mean_weight, 0.3);
  EXPECT_DOUBLE_EQ(o.objective.regret_weight, 2.0);
  EXPECT_EQ(o.objective.noise_draws, 4);
  EXPECT_EQ(o.validation_noise_draws, 6);
  EXPECT_TRUE(o.validation_cases_only);
  EXPECT_FALSE(TuneOptions{}.validation_cases_only);
  EXPECT_FALSE(o.parameters.equivalent);
  EXPECT_TRUE(o.parameters.fixed_gains);
  ASSERT_EQ(o.holdout.size(), 2u);
  EXPECT_EQ(o.holdout[1].name, "smooth-steps-p1.5");
  EXPECT_TRUE(parse_tune_options("[holdout]\nscenarios = []\n", "t.toml", TuneOptions{}).holdout.empty());
  auto error_of = [](const char* text) {
    try {
      parse_tune_options(text, "t.toml", TuneOptions{});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("[objective]\ncase_aggregate = \"max\"\n").find("objective.case_aggregate"), std::string::npos);
  EXPECT_NE(error_of("[search]\nstarts = 0\n").find("search.starts"), std::string::npos);
  EXPECT_NE(error_of("[search]\nrestarts = 0\n").find("search.restarts"), std::string::npos);
  EXPECT_NE(error_of("[search]\npareto_regret_weight = -1\n").find("search.pareto_regret_weight"), std::string::npos);
  EXPECT_NE(error_of("[search]\npareto_stage = 1\n").find("search.pareto_stage"), std::string::npos);
  const TuneOptions pareto =
      parse_tune_options("[search]\npareto_stage = true\npareto_regret_weight = 4\n", "t.toml", TuneOptions{});
  EXPECT_TRUE(pareto.pareto_stage);
  EXPECT_EQ(pareto.pareto_regret_weight, 4.0);
  EXPECT_NE(error_of("[search]\nxtol_rel = -1e-3\n").find("search.xtol_rel"), std::string::npos);
  EXPECT_NE(error_of("[search]\nxtol_rel = 1\n").find("search.xtol_rel"), std::string::npos);
  EXPECT_NE(error_of("[search]\npolish_min_gain = -0.1\n").find("search.polish_min_gain"), std::string::npos);
  EXPECT_NE(error_of("[search]\npolish_min_gain = nan\n").find("search.polish_min_gain"), std::string::npos);
  EXPECT_NE(error_of("[objective]\nnoise_draws = 0\n").find("objective.noise_draws"), std::string::npos);
  EXPECT_NE(error_of("[validation]\nnoise_draws = 0\n").find("validation.noise_draws"), std::string::npos);
  EXPECT_NE(error_of("[validation]\ncases_only = 1\n").find("validation.cases_only"), std::string::npos);
  EXPECT_NE(error_of("[holdout]\nnoise_draws = 2\n").find("holdout.noise_draws"), std::string::npos);
  EXPECT_NE(error_of("[holdout]\nscenarios = [\"sine-lo\"]\n").find("holdout.scenarios"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::tune
