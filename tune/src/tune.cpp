// The search: start point, global NLopt stage, local polish, each bounded by the budget, the
// time limit and the stop flag; the best point seen by the objective wrapper is the result,
// so a stage that ends by exception or forced stop loses nothing.
#include "pneuforce/tune/tune.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include <nlopt.hpp>

#include "pneuforce/core/error.hpp"

namespace pneuforce::tune {

namespace {

const std::map<std::string, nlopt::algorithm>& global_algorithms() {
  static const std::map<std::string, nlopt::algorithm> m = {
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM}, {"crs2", nlopt::GN_CRS2_LM},
      {"GN_ISRES", nlopt::GN_ISRES},     {"isres", nlopt::GN_ISRES},
      {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"direct-l", nlopt::GN_DIRECT_L},
      {"G_MLSL_LDS", nlopt::G_MLSL_LDS}, {"mlsl", nlopt::G_MLSL_LDS},
  };
  return m;
}

const std::map<std::string, nlopt::algorithm>& local_algorithms() {
  static const std::map<std::string, nlopt::algorithm> m = {
      {"LN_BOBYQA", nlopt::LN_BOBYQA},         {"bobyqa", nlopt::LN_BOBYQA},
      {"LN_SBPLX", nlopt::LN_SBPLX},           {"sbplx", nlopt::LN_SBPLX},
      {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}, {"neldermead", nlopt::LN_NELDERMEAD},
  };
  return m;
}

std::vector<std::string> names_of(const std::map<std::string, nlopt::algorithm>& m) {
  std::vector<std::string> out;
  out.reserve(m.size() + 1);
  for (const auto& [name, a] : m) out.push_back(name);
  out.push_back("none");
  return out;
}

std::string result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "success";
    case nlopt::STOPVAL_REACHED: return "stopval reached";
    case nlopt::FTOL_REACHED: return "ftol reached";
    case nlopt::XTOL_REACHED: return "xtol reached";
    case nlopt::MAXEVAL_REACHED: return "maxeval reached";
    case nlopt::MAXTIME_REACHED: return "maxtime reached";
    case nlopt::FORCED_STOP: return "forced stop";
    default: return "nlopt result " + std::to_string(static_cast<int>(r));
  }
}

using Clock = std::chrono::steady_clock;

// Everything the NLopt callback needs; it owns the history and the best point.
struct Search {
  Search(const TuneOptions& o, const Parameterisation& p, Objective& obj)
      : options(o), parameterisation(p), objective(obj) {}
  const TuneOptions& options;
  const Parameterisation& parameterisation;
  Objective& objective;
  Clock::time_point started = Clock::now();
  nlopt::opt* current = nullptr;
  std::string stage = "start";
  std::vector<double> cost_history, best_history;
  std::vector<double> best_x;
  double best_cost = std::numeric_limits<double>::infinity();
  bool interrupted = false, out_of_time = false;
  bool best_is_start = false;

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - started).count(); }
  long long evaluations() const { return static_cast<long long>(cost_history.size()); }
  bool must_stop() {
    if (options.stop && options.stop->load()) interrupted = true;
    if (options.time_limit_s > 0.0 && elapsed() >= options.time_limit_s) out_of_time = true;
    return interrupted || out_of_time || evaluations() >= options.budget;
  }

  // `exact` is the configuration itself when the caller has it (the start: its box point maps
  // back to it only up to round-off, and a switching controller can tell the difference).
  double evaluate(const double* x, unsigned n, const controller::ControllerConfig* exact = nullptr) {
    if (must_stop()) {
      if (current) current->force_stop();
      return best_cost;  // not an evaluation: nothing recorded
    }
    const std::vector<double> t(x, x + n);
    double cost;
    try {
      cost = objective.cost(exact ? *exact : parameterisation.to_config(t));
    } catch (const std::exception&) {
      cost = 2.0 * options.objective.failure_cost;  // never a crash, never NaN for the optimiser
    }
    cost_history.push_back(cost);
    if (cost < best_cost) {
      best_cost = cost;
      best_x = t;
      best_is_start = exact != nullptr;
    }
    best_history.push_back(best_cost);
    if (options.progress) {
      const double el = elapsed();
      const long long done = evaluations();
      double eta = el / static_cast<double>(done) * static_cast<double>(options.budget - done);
      if (options.time_limit_s > 0.0) eta = std::min(eta, options.time_limit_s - el);
      options.progress(TuneProgress{stage, done, options.budget, cost, best_cost, el, std::max(eta, 0.0)});
    }
    return cost;
  }
};

double nlopt_callback(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only
  return static_cast<Search*>(data)->evaluate(x, n);
}

StageReport run_stage(Search& search, const std::string& stage, const std::string& name, bool global,
                      long long stage_budget) {
  StageReport report{stage, name, 0, search.best_cost, 0.0, "skipped"};
  if (name == "none" || stage_budget <= 0 || search.must_stop()) return report;
  const auto& table = global ? global_algorithms() : local_algorithms();
  const unsigned n = static_cast<unsigned>(search.parameterisation.dimension());
  nlopt::opt opt(table.at(name), n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_min_objective(nlopt_callback, &search);
  opt.set_maxeval(static_cast<int>(std::min<long long>(stage_budget, std::numeric_limits<int>::max())));
  if (search.options.time_limit_s > 0.0) opt.set_maxtime(std::max(search.options.time_limit_s - search.elapsed(), 1e-3));
  nlopt::opt local;  // MLSL's local searches
  if (global && table.at(name) == nlopt::G_MLSL_LDS) {
    const std::string local_name = search.options.local_algorithm == "none" ? "LN_BOBYQA" : search.options.local_algorithm;
    local = nlopt::opt(local_algorithms().at(local_name), n);
    local.set_xtol_rel(1e-3);
    local.set_maxeval(std::max<int>(20, static_cast<int>(stage_budget / 10)));
    opt.set_local_optimizer(local);
  }
  if (!global) {
    opt.set_xtol_rel(1e-4);
    opt.set_initial_step(0.05);  // the polish starts from a good point: small moves in the box
  }
  std::vector<double> x = search.best_x;
  double f = search.best_cost;
  const long long before = search.evaluations();
  const double t0 = search.elapsed();
  search.current = &opt;
  search.stage = stage;
  try {
    report.result = result_name(opt.optimize(x, f));
  } catch (const nlopt::forced_stop&) {
    report.result = "forced stop";
  } catch (const nlopt::roundoff_limited&) {
    report.result = "roundoff limited";
  } catch (const std::exception& e) {
    report.result = std::string("stopped: ") + e.what();
  }
  search.current = nullptr;
  report.evaluations = search.evaluations() - before;
  report.best_cost = search.best_cost;
  report.time_s = search.elapsed() - t0;
  return report;
}

std::vector<EpisodeScore> nominal_episodes(const Evaluation& ev) {
  std::vector<EpisodeScore> out;
  for (const auto& e : ev.episodes)
    if (e.variant == 0) out.push_back(e);
  return out;
}

}  // namespace

std::vector<std::string> global_algorithm_names() { return names_of(global_algorithms()); }
std::vector<std::string> local_algorithm_names() { return names_of(local_algorithms()); }

bool TuneOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  std::string why;
  if (!start.IsValid(&why)) return refuse("start: " + why);
  if (!parameters.IsValid(&why)) return refuse("parameters." + why);
  if (!objective.IsValid(&why)) return refuse("objective." + why);
  if (!robust.IsValid(&why)) return refuse("robust." + why);
  if (global_algorithm != "none" && !global_algorithms().count(global_algorithm))
    return refuse("global_algorithm: unknown '" + global_algorithm + "' (GN_CRS2_LM, GN_ISRES, GN_DIRECT_L, G_MLSL_LDS or none)");
  if (local_algorithm != "none" && !local_algorithms().count(local_algorithm))
    return refuse("local_algorithm: unknown '" + local_algorithm + "' (LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD or none)");
  if (budget < 1) return refuse("budget: must be >= 1 evaluation");
  if (!(global_fraction >= 0.0 && global_fraction <= 1.0)) return refuse("global_fraction: must lie in [0, 1]");
  if (!(std::isfinite(time_limit_s) && time_limit_s >= 0.0)) return refuse("time_limit_s: must be >= 0 (0: none)");
  return true;
}

TuneResult tune(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("tune: " + why);
  if (!plant::is_valid(plant, &why)) throw InputError("tune: plant: " + why);
  const Parameterisation parameterisation(options.start, options.parameters);

  TuneResult result;
  PlantUncertainty fallback;
  if (options.robust.variants > 0 && (!uncertainty || uncertainty->empty()))
    fallback = PlantUncertainty::relative(plant, options.robust.relative_std);
  result.variants = draw_variants(plant, uncertainty && !uncertainty->empty() ? *uncertainty : fallback, options.robust);
  ObjectiveOptions objective_options = options.objective;
  if (options.robust.variants > 0) {
    objective_options.aggregate = options.robust.aggregate;
    objective_options.k_std = options.robust.k_std;
  }
  Objective objective(result.variants, objective_options);

  nlopt::srand(static_cast<unsigned long>(options.seed));
  Search search(options, parameterisation, objective);
  // The start is the first evaluation, so the result is never worse than it.
  const std::vector<double> x0 = parameterisation.to_vector(parameterisation.start());
  search.evaluate(x0.data(), static_cast<unsigned>(x0.size()), &parameterisation.start());
  if (search.best_x.empty()) search.best_x = x0, search.best_is_start = true;

  TuneSummary& s = result.summary;
  const long long remaining = options.budget - search.evaluations();
  const long long global_budget = options.local_algorithm == "none"
                                      ? remaining
                                      : static_cast<long long>(std::llround(options.global_fraction * static_cast<double>(remaining)));
  s.stages.push_back(run_stage(search, "global", options.global_algorithm, true, global_budget));
  s.stages.push_back(run_stage(search, "local", options.local_algorithm, false, options.budget - search.evaluations()));
  // A local method that converged before its budget is restarted from its result: a fresh
  // trust region (or simplex) often goes further (docs/tuning.md, "Search"), until a restart
  // no longer improves by more than 1e-4 relative.
  for (int restart = 1; options.local_algorithm != "none" && !search.must_stop(); ++restart) {
    const double before = search.best_cost;
    const StageReport& last = s.stages.back();
    if (last.result.find("xtol") == std::string::npos && last.result.find("ftol") == std::string::npos &&
        last.result != "success")
      break;
    s.stages.push_back(run_stage(search, "local-" + std::to_string(restart), options.local_algorithm, false,
                                 options.budget - search.evaluations()));
    if (!(search.best_cost < before * (1.0 - 1e-4))) break;
  }

  result.start = parameterisation.start();
  result.best_vector = search.best_x;
  result.best = search.best_is_start ? result.start : parameterisation.to_config(search.best_x);
  result.cost_history = std::move(search.cost_history);
  result.best_history = std::move(search.best_history);
  result.start_evaluation = objective.evaluate(result.start);
  result.best_evaluation = objective.evaluate(result.best);

  s.ok = true;
  s.controller_kind = controller::kind_name(options.start.kind);
  s.dimension = parameterisation.dimension();
  s.evaluations = static_cast<long long>(result.cost_history.size());
  s.start_cost = result.start_evaluation.cost;
  s.best_cost = result.best_evaluation.cost;
  s.time_s = search.elapsed();
  s.variants = static_cast<int>(result.variants.size());
  s.scenarios = static_cast<int>(objective_options.scenarios.size());
  s.threads = objective.threads();
  s.aggregate = to_string(objective_options.aggregate);
  s.error_metric = to_string(objective_options.error_metric);
  s.normalisation = to_string(objective_options.normalisation);
  s.termination = search.interrupted ? "interrupted" : search.out_of_time ? "time limit"
                  : s.evaluations >= options.budget ? "budget" : "converged";
  s.message = s.termination == "interrupted" ? "stopped by request; the best point so far is kept" : "";
  const auto start_values = parameterisation.physical_values(result.start);
  const auto tuned_values = parameterisation.physical_values(result.best);
  for (int i = 0; i < s.dimension; ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.parameters.push_back(ParameterReport{parameterisation.coordinates()[k], start_values[k], tuned_values[k]});
  }
  s.start_episodes = nominal_episodes(result.start_evaluation);
  s.tuned_episodes = nominal_episodes(result.best_evaluation);
  return result;
}

}  // namespace pneuforce::tune
