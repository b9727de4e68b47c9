// Reading TuneOptions from TOML and writing them as JSON.
#include "pneuforce/tune/config.hpp"

#include <cmath>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"
#include "pneuforce/controller/factory.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/presets.hpp"

namespace pneuforce::tune {

namespace {

// A TOML list of scenario names (sim::scenarios_by_name), at least one.
std::vector<sim::Scenario> scenarios_by_name(const std::vector<std::string>& names) {
  auto out = sim::scenarios_by_name(names);
  if (out.empty()) throw InputError("expected at least one scenario");
  return out;
}

// Tables that hold arrays are walked key by key (TableReader reads scalars only), so the
// unknown-key check is done here against the list of known keys.
void refuse_unknown(TableReader& r, std::initializer_list<const char*> known) {
  const std::set<std::string_view> names(known.begin(), known.end());
  for (const auto& [key, value] : r.raw())
    if (!names.contains(key.str())) r.fail(key.str(), "unknown key");
}

// Counts and seeds go through TableReader::whole_number (robust.variants = 3.2e110 was an
// undefined cast; found by fuzz_tune_config).
constexpr double kTwoTo31 = 2147483648.0;
constexpr double kTwoTo63 = 9223372036854775808.0;
constexpr double kTwoTo64 = 18446744073709551616.0;

std::vector<double> number_array(TableReader& r, std::string_view key) {
  const toml::array* a = r.raw().get(key)->as_array();
  if (!a) r.fail(key, "expected an array of numbers");
  std::vector<double> out;
  for (const auto& n : *a) {
    if (auto i = n.value_exact<int64_t>())
      out.push_back(static_cast<double>(*i));
    else if (auto d = n.value_exact<double>())
      out.push_back(*d);
    else
      r.fail(key, "expected an array of numbers");
  }
  return out;
}

std::vector<std::string> string_array(TableReader& r, std::string_view key) {
  const toml::array* a = r.raw().get(key)->as_array();
  if (!a) r.fail(key, "expected an array of strings");
  std::vector<std::string> out;
  for (const auto& n : *a) {
    auto s = n.value_exact<std::string>();
    if (!s) r.fail(key, "expected an array of strings");
    out.push_back(*s);
  }
  return out;
}

template <class Options>
void validate(TableReader& r, const Options& o, const char* fallback_key) {
  std::string why;
  if (o.IsValid(&why)) return;
  const auto colon = why.find(':');
  const std::string key = why.substr(0, colon);
  r.fail(r.has(key) ? key : fallback_key, colon == std::string::npos ? why : why.substr(colon + 2));
}

void read_search(TableReader r, TuneOptions& o) {
  o.global_algorithm = r.string("global", o.global_algorithm);
  o.local_algorithm = r.string("local", o.local_algorithm);
  o.budget = r.whole_number<long long>("budget", o.budget, 1.0, kTwoTo63, "expected a whole number in [1, 2^63)");
  o.global_fraction = r.number("global_fraction", o.global_fraction);
  o.time_limit_s = r.number("time_limit_s", o.time_limit_s);
  o.seed = r.whole_number<std::uint64_t>("seed", o.seed, 0.0, kTwoTo64, "expected a whole number in [0, 2^64)");
  o.starts = r.whole_number<int>("starts", o.starts, 1.0, kTwoTo31, "expected a whole number in [1, 2^31)");
  o.design_points = r.whole_number<int>("design_points", o.design_points, 0.0, kTwoTo31,
                                        "expected a whole number in [0, 2^31) (0: 2*(core dimension + 1))");
  o.design_radius = r.number("design_radius", o.design_radius);
  o.staged = r.boolean("staged", o.staged);
  o.restarts = r.whole_number<int>("restarts", o.restarts, 1.0, kTwoTo31, "expected a whole number in [1, 2^31)");
  o.xtol_rel = r.number("xtol_rel", o.xtol_rel);
  o.polish_min_gain = r.number("polish_min_gain", o.polish_min_gain);
  o.pareto_stage = r.boolean("pareto_stage", o.pareto_stage);
  o.pareto_regret_weight = r.number("pareto_regret_weight", o.pareto_regret_weight);
  if (auto y = r.optional_string("yardstick")) {
    if (auto parsed = parse_yardstick(*y))
      o.yardstick = *parsed;
    else
      r.fail("yardstick", "expected \"start\" or \"reference\", got \"" + *y + "\"");
  }
  r.finish();
  std::string why;
  if (!o.IsValid(&why)) {
    const std::string key = why.substr(0, why.find(':'));
    if (key == "global_algorithm") r.fail("global", why.substr(why.find(':') + 2));
    if (key == "local_algorithm") r.fail("local", why.substr(why.find(':') + 2));
    if (r.has(key)) r.fail(key, why.substr(why.find(':') + 2));
  }
}

controller::ControllerConfig reference_controller(TableReader& r, const std::string& value,
                                                  const std::string& config_dir) {
  if (controller::is_builtin_controller(value)) return controller::builtin_controller_config(value);
  // The hand-set SMFC with equivalent control; tune() builds its model term on the plant tuned on.
  if (value == "smfc+eq") return make_preset(Preset::smfc, plant::simulated_rig_params(), true).start;
  std::filesystem::path p(value);
  if (p.is_relative() && !config_dir.empty()) p = std::filesystem::path(config_dir) / p;
  if (!std::filesystem::is_regular_file(p))
    r.fail("reference", "expected pi, smc, smfc, smfc+eq or a controller TOML file, got '" + value + "'");
  return controller::load_controller_config(p.string());
}

void read_objective(TableReader r, ObjectiveOptions& o, const std::string& config_dir) {
  refuse_unknown(
      r, {"scenarios", "error_metric", "normalisation", "reference", "error_weight", "chattering_weight", "air_weight",
          "chattering_scale_per_s", "air_scale_g_per_s", "rig", "seed", "noise_draws", "failure_cost", "max_error_n",
          "threads", "case_aggregate", "regret_weight", "soft_max_temperature", "soft_max_mean_weight"});
  if (r.has("scenarios")) {
    try {
      o.scenarios = scenarios_by_name(string_array(r, "scenarios"));
    } catch (const InputError& e) {
      r.fail("scenarios", e.what());
    }
  }
  if (auto m = r.optional_string("error_metric")) {
    if (*m == "iae")
      o.error_metric = ErrorMetric::iae;
    else if (*m == "ise")
      o.error_metric = ErrorMetric::ise;
    else if (*m == "itae")
      o.error_metric = ErrorMetric::itae;
    else
      r.fail("error_metric", "expected \"iae\", \"ise\" or \"itae\", got \"" + *m + "\"");
  }
  if (auto n = r.optional_string("normalisation")) {
    if (*n == "reference")
      o.normalisation = Normalisation::reference_controller;
    else if (*n == "range")
      o.normalisation = Normalisation::range_duration;
    else
      r.fail("normalisation", "expected \"reference\" or \"range\", got \"" + *n + "\"");
  }
  if (auto ref = r.optional_string("reference")) o.reference = reference_controller(r, *ref, config_dir);
  o.error_weight = r.number("error_weight", o.error_weight);
  o.chattering_weight = r.number("chattering_weight", o.chattering_weight);
  o.air_weight = r.number("air_weight", o.air_weight);
  o.chattering_scale_per_s = r.number("chattering_scale_per_s", o.chattering_scale_per_s);
  o.air_scale_g_per_s = r.number("air_scale_g_per_s", o.air_scale_g_per_s);
  if (auto m = r.optional_string("rig")) {
    if (*m == "ideal")
      o.rig = RigMode::ideal;
    else if (*m == "model")
      o.rig = RigMode::model;
    else if (*m == "noisy")
      o.rig = RigMode::noisy;
    else
      r.fail("rig", "expected \"ideal\", \"model\" or \"noisy\", got \"" + *m + "\"");
  }
  o.seed = r.whole_number<std::uint64_t>("seed", o.seed, 0.0, kTwoTo64, "expected a whole number in [0, 2^64)");
  o.noise_draws =
      r.whole_number<int>("noise_draws", o.noise_draws, 1.0, 1000.0, "expected a whole number in [1, 1000]");
  o.failure_cost = r.number("failure_cost", o.failure_cost);
  o.max_error_n = r.number("max_error_n", o.max_error_n);
  o.threads =
      r.whole_number<int>("threads", o.threads, 0.0, kTwoTo31, "expected a whole number in [0, 2^31) (0: every core)");
  if (auto a = r.optional_string("case_aggregate")) {
    if (auto parsed = parse_case_aggregate(*a))
      o.case_aggregate = *parsed;
    else
      r.fail("case_aggregate", "expected \"mean\", \"regret\", \"soft_max\" or \"geometric\", got \"" + *a + "\"");
  }
  o.regret_weight = r.number("regret_weight", o.regret_weight);
  o.soft_max_temperature = r.number("soft_max_temperature", o.soft_max_temperature);
  o.soft_max_mean_weight = r.number("soft_max_mean_weight", o.soft_max_mean_weight);
  validate(r, o, "scenarios");
}

void read_system(TableReader r, SystemSelection& s) {
  s.input_scale = r.boolean("input_scale", s.input_scale);
  s.in_breakpoints = r.boolean("in_breakpoints", s.in_breakpoints);
  s.out_breakpoints = r.boolean("out_breakpoints", s.out_breakpoints);
  s.gain_min = r.boolean("gain_min", s.gain_min);
  s.gain_max = r.boolean("gain_max", s.gain_max);
  r.finish();
}

void read_parameters(TableReader r, ParameterSelection& p) {
  p.share_valves = r.boolean("share_valves", p.share_valves);
  p.eps = r.boolean("eps", p.eps);
  p.filter_hz = r.boolean("filter_hz", p.filter_hz);
  p.beta = r.boolean("beta", p.beta);
  p.equivalent = r.boolean("equivalent", p.equivalent);
  p.damping = r.boolean("damping", p.damping);
  p.smc_alpha = r.boolean("smc_alpha", p.smc_alpha);
  p.fixed_gains = r.boolean("fixed_gains", p.fixed_gains);
  p.min_gap = r.number("min_gap", p.min_gap);
  for (auto [key, sel] : {std::pair{"c1", &p.c1}, std::pair{"alpha1", &p.alpha1}, std::pair{"alpha2", &p.alpha2},
                          std::pair{"lambda", &p.lambda}})
    if (auto t = r.table(key)) read_system(*t, *sel);
  if (auto b = r.table("bounds")) {
    b->for_each([&](const std::string& key, const toml::node&) {
      const auto v = number_array(*b, key);
      if (v.size() != 2 || !(v[0] < v[1])) b->fail(key, "expected [lower, upper] with lower < upper");
      p.bounds[key] = {v[0], v[1]};
    });
  }
  r.finish();
  validate(r, p, "min_gap");
}

// `scenarios = [...]` of [holdout] or [validation]: replaces the set ([]: none).
void read_scenarios(TableReader& t, std::vector<sim::Scenario>& out) {
  if (!t.has("scenarios")) return;
  const auto names = string_array(t, "scenarios");
  try {
    out = names.empty() ? std::vector<sim::Scenario>{} : scenarios_by_name(names);
  } catch (const InputError& e) {
    t.fail("scenarios", e.what());
  }
}

void read_holdout(TableReader& t, TuneOptions& o) {
  refuse_unknown(t, {"scenarios"});
  read_scenarios(t, o.holdout);
}

// [validation] also takes `noise_draws` and `cases_only` (TuneOptions::validation_noise_draws,
// validation_cases_only).
void read_validation(TableReader& t, TuneOptions& o) {
  refuse_unknown(t, {"scenarios", "noise_draws", "cases_only"});
  o.validation_noise_draws =
      t.whole_number<int>("noise_draws", o.validation_noise_draws, 1.0, 1000.0, "expected a whole number in [1, 1000]");
  o.validation_cases_only = t.boolean("cases_only", o.validation_cases_only);
  read_scenarios(t, o.validation);
}

void read_robust(TableReader r, RobustOptions& o) {
  refuse_unknown(r, {"variants", "aggregate", "k_std", "payloads_kg", "sigma_scale", "relative_std", "seed"});
  o.variants = r.whole_number<int>("variants", o.variants, 0.0, kTwoTo31, "expected a whole number in [0, 2^31)");
  if (auto a = r.optional_string("aggregate")) {
    if (*a == "mean")
      o.aggregate = Aggregate::mean;
    else if (*a == "mean+k*std" || *a == "mean_std")
      o.aggregate = Aggregate::mean_plus_k_std;
    else if (*a == "worst")
      o.aggregate = Aggregate::worst;
    else
      r.fail("aggregate", "expected \"mean\", \"mean+k*std\" or \"worst\", got \"" + *a + "\"");
  }
  o.k_std = r.number("k_std", o.k_std);
  if (r.has("payloads_kg")) o.payloads_kg = number_array(r, "payloads_kg");
  o.sigma_scale = r.number("sigma_scale", o.sigma_scale);
  o.relative_std = r.number("relative_std", o.relative_std);
  o.seed = r.whole_number<std::uint64_t>("seed", o.seed, 0.0, kTwoTo64, "expected a whole number in [0, 2^64)");
  validate(r, o, "variants");
}

TuneOptions read(const toml::table& root, const std::string& source, const std::string& config_dir,
                 const TuneOptions& base) {
  TuneOptions o = base;
  TableReader r(root, source);
  if (auto t = r.table("search")) read_search(*t, o);
  if (auto t = r.table("holdout")) read_holdout(*t, o);
  if (auto t = r.table("validation")) read_validation(*t, o);
  if (auto t = r.table("objective")) read_objective(*t, o.objective, config_dir);
  if (auto t = r.table("parameters")) read_parameters(*t, o.parameters);
  if (auto t = r.table("robust")) read_robust(*t, o.robust);
  r.finish();
  return o;
}

}  // namespace

TuneOptions load_tune_options(const std::string& path, const TuneOptions& base) {
  const toml::table root = parse_toml_file(path);
  return read(root, path, std::filesystem::path(path).parent_path().string(), base);
}

TuneOptions parse_tune_options(std::string_view text, const std::string& source_name, const TuneOptions& base) {
  const toml::table root = parse_toml_string(text, source_name);
  return read(root, source_name, "", base);
}

std::string tune_options_to_json(const TuneOptions& o) {
  const StoppingRule rule = stopping_rule(o);
  nlohmann::ordered_json j;
  j["controller"] = controller::kind_name(o.start.kind);
  j["search"] = {{"global", o.global_algorithm},
                 {"local", o.local_algorithm},
                 {"budget", o.budget},
                 {"global_fraction", o.global_fraction},
                 {"time_limit_s", o.time_limit_s},
                 {"seed", o.seed},
                 {"starts", o.starts},
                 {"design_points", o.design_points},
                 {"design_radius", o.design_radius},
                 {"staged", o.staged},
                 {"restarts", o.restarts},
                 {"xtol_rel", rule.xtol_rel},  // as resolved by the rig
                 {"polish_min_gain", rule.polish_min_gain},
                 {"pareto_stage", o.pareto_stage},
                 {"pareto_regret_weight", o.pareto_regret_weight},
                 {"yardstick", to_string(o.yardstick)},
                 {"baselines", o.baselines.size()},
                 {"warm_starts", o.warm_starts.size()}};
  nlohmann::ordered_json holdout = nlohmann::ordered_json::array();
  for (const auto& s : o.holdout) holdout.push_back(s.name);
  j["holdout"] = holdout;
  nlohmann::ordered_json validation = nlohmann::ordered_json::array();
  for (const auto& s : o.validation) validation.push_back(s.name);
  j["validation"] = validation;
  j["validation_noise_draws"] = o.validation_noise_draws;
  j["validation_cases_only"] = o.validation_cases_only;
  const ObjectiveOptions& b = o.objective;
  nlohmann::ordered_json scen = nlohmann::ordered_json::array();
  for (const auto& s : b.scenarios) scen.push_back(s.name);
  j["objective"] = {{"scenarios", scen},
                    {"error_metric", to_string(b.error_metric)},
                    {"normalisation", to_string(b.normalisation)},
                    {"reference", controller::kind_name(b.reference.kind)},
                    {"reference_terms", controller_terms(b.reference)},
                    {"error_weight", b.error_weight},
                    {"chattering_weight", b.chattering_weight},
                    {"air_weight", b.air_weight},
                    {"chattering_scale_per_s", b.chattering_scale_per_s},
                    {"air_scale_g_per_s", b.air_scale_g_per_s},
                    {"rig", to_string(b.rig)},
                    {"seed", b.seed},
                    {"noise_draws", b.noise_draws},
                    {"failure_cost", b.failure_cost},
                    {"max_error_n", b.max_error_n},
                    {"threads", b.threads},
                    {"case_aggregate", to_string(b.case_aggregate)},
                    {"regret_weight", b.regret_weight},
                    {"soft_max_temperature", b.soft_max_temperature},
                    {"soft_max_mean_weight", b.soft_max_mean_weight}};
  const ParameterSelection& p = o.parameters;
  auto system = [](const SystemSelection& s) {
    return nlohmann::ordered_json{{"input_scale", s.input_scale},
                                  {"in_breakpoints", s.in_breakpoints},
                                  {"out_breakpoints", s.out_breakpoints},
                                  {"gain_min", s.gain_min},
                                  {"gain_max", s.gain_max}};
  };
  nlohmann::ordered_json bounds = nlohmann::ordered_json::object();
  for (const auto& [name, lu] : p.bounds) bounds[name] = {lu.first, lu.second};
  j["parameters"] = {{"share_valves", p.share_valves}, {"eps", p.eps},
                     {"filter_hz", p.filter_hz},       {"beta", p.beta},
                     {"equivalent", p.equivalent},     {"damping", p.damping},
                     {"smc_alpha", p.smc_alpha},       {"fixed_gains", p.fixed_gains},
                     {"min_gap", p.min_gap},           {"c1", system(p.c1)},
                     {"alpha1", system(p.alpha1)},     {"alpha2", system(p.alpha2)},
                     {"lambda", system(p.lambda)},     {"bounds", bounds}};
  const RobustOptions& r = o.robust;
  j["robust"] = {{"variants", r.variants},
                 {"aggregate", to_string(r.aggregate)},
                 {"k_std", r.k_std},
                 {"payloads_kg", r.payloads_kg},
                 {"sigma_scale", r.sigma_scale},
                 {"relative_std", r.relative_std},
                 {"seed", r.seed}};
  return j.dump();
}

}  // namespace pneuforce::tune
