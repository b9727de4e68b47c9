// The search (docs/tuning.md, "Search"): the start and the warm starts scored exactly, an
// optional NLopt global stage, a low-discrepancy design around the best, multi-start local
// searches on the core coordinates, then the scales, the breakpoints and a polish of all with
// restarts. Every stage is bounded by the budget, the time limit and the stop flag; the best
// point seen by the objective wrapper is the result, so a stage that ends by exception or
// forced stop loses nothing, and the stage's status says what ended it.
#include "pneuforce/tune/tune.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include <nlopt.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/tune/presets.hpp"

namespace pneuforce::tune {

namespace {

const std::map<std::string, nlopt::algorithm>& global_algorithms() {
  static const std::map<std::string, nlopt::algorithm> m = {
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM}, {"crs2", nlopt::GN_CRS2_LM},         {"GN_ISRES", nlopt::GN_ISRES},
      {"isres", nlopt::GN_ISRES},        {"GN_DIRECT_L", nlopt::GN_DIRECT_L}, {"direct-l", nlopt::GN_DIRECT_L},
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
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "maxeval reached";
    case nlopt::MAXTIME_REACHED:
      return "maxtime reached";
    case nlopt::FORCED_STOP:
      return "forced stop";
    default:
      return "nlopt result " + std::to_string(static_cast<int>(r));
  }
}

using Clock = std::chrono::steady_clock;

// Everything the NLopt callback needs; it owns the history and the best point. A stage moves
// the coordinates in `free` only; the others stay at `base`.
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
  std::optional<controller::ControllerConfig> best_exact;  // when the best is a start scored as itself
  double best_cost = std::numeric_limits<double>::infinity();
  double stage_best = std::numeric_limits<double>::infinity();
  std::vector<double> stage_best_x;  // where stage_best was
  std::vector<int> free;
  std::vector<double> base;
  bool interrupted = false, out_of_time = false;
  bool short_of_budget = false;  // the polish wanted another round and what is left cannot afford one
  std::string callback_error;    // what a progress callback threw (it fails the stage)

  double elapsed() const { return std::chrono::duration<double>(Clock::now() - started).count(); }
  long long evaluations() const { return static_cast<long long>(cost_history.size()); }
  long long left() const { return std::max<long long>(options.budget - evaluations(), 0); }
  bool must_stop() {
    if (options.stop && options.stop->load()) interrupted = true;
    if (options.time_limit_s > 0.0 && elapsed() >= options.time_limit_s) out_of_time = true;
    return interrupted || out_of_time || evaluations() >= options.budget;
  }

  // Records one evaluation; `exact` is the configuration itself when the caller has it (a
  // start: its box point maps back to it only up to round-off, which a switching controller
  // can tell).
  void record(const std::vector<double>& t, double cost, const controller::ControllerConfig* exact) {
    cost_history.push_back(cost);
    if (cost < stage_best) stage_best = cost, stage_best_x = t;
    if (cost < best_cost) {
      best_cost = cost;
      best_x = t;
      best_exact = exact ? std::optional(*exact) : std::nullopt;
    }
    best_history.push_back(best_cost);
    if (options.progress) {
      const double el = elapsed();
      const long long done = evaluations();
      double eta = el / static_cast<double>(done) * static_cast<double>(options.budget - done);
      if (options.time_limit_s > 0.0) eta = std::min(eta, options.time_limit_s - el);
      try {
        options.progress(TuneProgress{stage, done, options.budget, cost, best_cost, el, std::max(eta, 0.0)});
      } catch (const std::exception& e) {
        callback_error = std::string("progress callback threw: ") + e.what();
        throw;
      }
    }
  }

  double evaluate(const std::vector<double>& t, const controller::ControllerConfig* exact = nullptr) {
    double cost;
    try {
      cost = objective.cost(exact ? *exact : parameterisation.to_config(t));
    } catch (const std::exception&) {
      cost = 2.0 * options.objective.failure_cost;  // never a crash, never NaN for the optimiser
    }
    record(t, cost, exact);
    return cost;
  }

  // The NLopt callback's view: y holds the free coordinates.
  double evaluate_free(const double* y, unsigned m) {
    if (must_stop()) {
      if (current) current->force_stop();
      return best_cost;  // not an evaluation: nothing recorded
    }
    std::vector<double> t = base;
    for (unsigned i = 0; i < m; ++i) t[static_cast<std::size_t>(free[i])] = y[i];
    return evaluate(t);
  }
};

double nlopt_callback(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only
  return static_cast<Search*>(data)->evaluate_free(x, n);
}

Termination stop_reason(const Search& search) {
  if (search.interrupted) return Termination::interrupted;
  if (search.out_of_time) return Termination::time_limit;
  return Termination::budget;
}

Termination status_of(nlopt::result r, const Search& search) {
  switch (r) {
    case nlopt::MAXEVAL_REACHED:
      return Termination::budget;
    case nlopt::MAXTIME_REACHED:
      return Termination::time_limit;
    case nlopt::FORCED_STOP:
      return stop_reason(search);
    default:
      return Termination::converged;
  }
}

struct StageSpec {
  std::string stage;
  std::string algorithm;  // a name of the global or the local table
  bool global = false;
  std::vector<int> free;   // coordinates moved
  std::vector<double> x0;  // full point it starts from
  long long budget = 0;
  double initial_step = 0.05;
};

StageReport run_stage(Search& search, const StageSpec& spec) {
  StageReport report;
  report.stage = spec.stage;
  report.algorithm = spec.algorithm;
  report.dimension = static_cast<int>(spec.free.size());
  report.best_cost = report.stage_cost = search.best_cost;
  report.result = "skipped";
  if (spec.algorithm == "none" || spec.free.empty() || spec.budget <= 0 || search.must_stop()) {
    if (search.must_stop()) report.status = stop_reason(search);
    return report;
  }
  const unsigned m = static_cast<unsigned>(spec.free.size());
  // BOBYQA's quadratic model needs two coordinates; a single one is searched by subplex.
  std::string name = spec.algorithm;
  if (!spec.global && m < 2 && local_algorithms().at(name) == nlopt::LN_BOBYQA) name = "LN_SBPLX";
  const auto& table = spec.global ? global_algorithms() : local_algorithms();
  nlopt::opt opt(table.at(name), m);
  opt.set_lower_bounds(std::vector<double>(m, 0.0));
  opt.set_upper_bounds(std::vector<double>(m, 1.0));
  opt.set_min_objective(nlopt_callback, &search);
  opt.set_maxeval(static_cast<int>(std::min<long long>(spec.budget, std::numeric_limits<int>::max())));
  if (search.options.time_limit_s > 0.0)
    opt.set_maxtime(std::max(search.options.time_limit_s - search.elapsed(), 1e-3));
  nlopt::opt local;  // MLSL's local searches
  if (spec.global && table.at(name) == nlopt::G_MLSL_LDS) {
    const std::string local_name =
        search.options.local_algorithm == "none" ? "LN_BOBYQA" : search.options.local_algorithm;
    local = nlopt::opt(local_algorithms().at(local_name), m);
    local.set_xtol_rel(1e-3);
    local.set_maxeval(std::max<int>(20, static_cast<int>(spec.budget / 10)));
    opt.set_local_optimizer(local);
  }
  if (!spec.global) {
    opt.set_xtol_rel(stopping_rule(search.options).xtol_rel);
    opt.set_initial_step(spec.initial_step);
  }
  search.base = spec.x0;
  search.free = spec.free;
  std::vector<double> y(m);
  for (unsigned i = 0; i < m; ++i) y[i] = std::clamp(spec.x0[static_cast<std::size_t>(spec.free[i])], 0.0, 1.0);
  double f = 0.0;
  const long long before = search.evaluations();
  const double t0 = search.elapsed();
  search.current = &opt;
  search.stage = spec.stage;
  search.stage_best = std::numeric_limits<double>::infinity();
  search.stage_best_x.clear();
  try {
    const nlopt::result r = opt.optimize(y, f);
    report.result = result_name(r);
    report.status = status_of(r, search);
  } catch (const nlopt::forced_stop&) {
    report.result = "forced stop";
    report.status = stop_reason(search);
  } catch (const nlopt::roundoff_limited&) {
    report.result = "roundoff limited";  // it cannot improve further: converged as far as it goes
    report.status = Termination::converged;
  } catch (const std::exception& e) {
    report.result = search.callback_error.empty() ? std::string(e.what())
                                                  : std::string(e.what()) + " (" + search.callback_error + ")";
    report.status = Termination::failed;
  }
  search.current = nullptr;
  if (name != spec.algorithm) report.algorithm = name;
  report.evaluations = search.evaluations() - before;
  report.best_cost = search.best_cost;
  report.stage_cost = search.stage_best;
  report.best_x = search.stage_best_x;
  report.time_s = search.elapsed() - t0;
  return report;
}

std::vector<EpisodeScore> nominal_episodes(const Evaluation& ev) {
  std::vector<EpisodeScore> out;
  for (const auto& e : ev.episodes)
    if (e.variant == 0) out.push_back(e);
  return out;
}

std::vector<int> group_indices(const Parameterisation& p, std::initializer_list<CoordinateGroup> groups) {
  std::vector<int> out;
  for (int i = 0; i < p.dimension(); ++i)
    if (std::find(groups.begin(), groups.end(), p.coordinates()[static_cast<std::size_t>(i)].group) != groups.end())
      out.push_back(i);
  return out;
}

// A Kronecker (additive recurrence) low-discrepancy sequence in m dimensions: point k is
// frac(0.5 + k*a) with a_j = phi^-(j+1), phi the root of x^(m+1) = x + 1 (Roberts' R_m).
std::vector<std::vector<double>> kronecker_points(int m, int count) {
  double phi = 2.0;
  for (int i = 0; i < 50; ++i) phi = std::pow(1.0 + phi, 1.0 / (m + 1.0));
  std::vector<double> a(static_cast<std::size_t>(m));
  for (int j = 0; j < m; ++j) a[static_cast<std::size_t>(j)] = std::fmod(std::pow(1.0 / phi, j + 1.0), 1.0);
  std::vector<std::vector<double>> out;
  for (int k = 1; k <= count; ++k) {
    std::vector<double> u(static_cast<std::size_t>(m));
    for (int j = 0; j < m; ++j)
      u[static_cast<std::size_t>(j)] = std::fmod(0.5 + k * a[static_cast<std::size_t>(j)], 1.0);
    out.push_back(std::move(u));
  }
  return out;
}

double box_distance(const std::vector<double>& a, const std::vector<double>& b, const std::vector<int>& idx) {
  double d = 0.0;
  for (int i : idx) d = std::max(d, std::abs(a[static_cast<std::size_t>(i)] - b[static_cast<std::size_t>(i)]));
  return d;
}

// The yardstick of TuneOptions::baselines: per episode, the lowest cost of any of them.
Evaluation best_per_case(Objective& objective, const std::vector<controller::ControllerConfig>& baselines) {
  Evaluation best = objective.evaluate(baselines.front());
  for (std::size_t i = 1; i < baselines.size(); ++i) {
    const Evaluation ev = objective.evaluate(baselines[i]);
    for (std::size_t k = 0; k < best.episodes.size(); ++k)
      if (ev.episodes[k].cost < best.episodes[k].cost) best.episodes[k] = ev.episodes[k];
  }
  return best;
}

void set_equivalent_plant(controller::ControllerConfig& c, const plant::Params& plant) {
  controller::EquivalentControlConfig& eq = controller::equivalent_of(c);
  if (eq.enabled) eq.plant = plant;
}

// The objective as tune() scores it: a model-based reference built on the plant tuned on, and
// with robust variants their aggregate over plants.
ObjectiveOptions objective_options_on(const plant::Params& plant, const TuneOptions& options) {
  ObjectiveOptions o = options.objective;
  set_equivalent_plant(o.reference, plant);  // a model-based yardstick is built on this plant too
  if (options.robust.variants > 0) {
    o.aggregate = options.robust.aggregate;
    o.k_std = options.robust.k_std;
  }
  return o;
}

// The controllers whose per-case best is every case's yardstick (empty: the start's own costs).
std::vector<controller::ControllerConfig> yardstick_baselines(const plant::Params& plant, const TuneOptions& options,
                                                              const ObjectiveOptions& objective_options) {
  std::vector<controller::ControllerConfig> baselines = options.baselines;
  if (baselines.empty() && options.yardstick == Yardstick::reference) baselines.push_back(objective_options.reference);
  for (auto& b : baselines) set_equivalent_plant(b, plant);
  return baselines;
}

}  // namespace

const char* to_string(Termination termination) {
  switch (termination) {
    case Termination::converged:
      return "converged";
    case Termination::budget:
      return "budget";
    case Termination::time_limit:
      return "time_limit";
    case Termination::interrupted:
      return "interrupted";
    case Termination::failed:
      return "failed";
  }
  return "?";
}

const char* to_string(Yardstick yardstick) { return yardstick == Yardstick::start ? "start" : "reference"; }

std::optional<Yardstick> parse_yardstick(std::string_view name) {
  if (name == "start") return Yardstick::start;
  if (name == "reference") return Yardstick::reference;
  return std::nullopt;
}

std::optional<Termination> parse_termination(std::string_view name) {
  if (name == "time limit") return Termination::time_limit;
  for (Termination t : {Termination::converged, Termination::budget, Termination::time_limit, Termination::interrupted,
                        Termination::failed})
    if (name == to_string(t)) return t;
  return std::nullopt;
}

std::vector<std::string> global_algorithm_names() { return names_of(global_algorithms()); }
std::vector<std::string> local_algorithm_names() { return names_of(local_algorithms()); }

std::vector<sim::Scenario> default_validation_scenarios() {
  return sim::scenarios_by_name({"smooth-steps-p0.5", "multisine-p2.5", "sine-1.5hz-p2.5"});
}

std::vector<sim::Scenario> default_holdout_scenarios() {
  return sim::scenarios_by_name({"sine-1hz-p1.5", "sine-3hz-p1.5", "multisine-p1.5", "smooth-steps-p1.5"});
}

StoppingRule stopping_rule(const TuneOptions& options) {
  const bool noisy = options.objective.rig == RigMode::noisy;
  StoppingRule r;
  r.xtol_rel = options.xtol_rel > 0.0 ? options.xtol_rel : noisy ? 3e-3 : 1e-4;
  r.polish_min_gain = options.polish_min_gain > 0.0 ? options.polish_min_gain : noisy ? 1e-2 : 1e-4;
  return r;
}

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
    return refuse("global_algorithm: unknown '" + global_algorithm +
                  "' (GN_CRS2_LM, GN_ISRES, GN_DIRECT_L, G_MLSL_LDS or none)");
  if (local_algorithm != "none" && !local_algorithms().count(local_algorithm))
    return refuse("local_algorithm: unknown '" + local_algorithm + "' (LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD or none)");
  if (budget < 1) return refuse("budget: must be >= 1 evaluation");
  if (!(global_fraction >= 0.0 && global_fraction <= 1.0)) return refuse("global_fraction: must lie in [0, 1]");
  if (!(std::isfinite(time_limit_s) && time_limit_s >= 0.0)) return refuse("time_limit_s: must be >= 0 (0: none)");
  if (starts < 1) return refuse("starts: must be >= 1");
  if (design_points < 0) return refuse("design_points: must be >= 0 (0: 2*(core dimension + 1))");
  if (!(design_radius > 0.0 && design_radius <= 0.5)) return refuse("design_radius: must lie in (0, 0.5]");
  if (restarts < 1) return refuse("restarts: must be >= 1");
  if (budget < restarts) return refuse("budget: must be >= restarts (one evaluation each)");
  if (validation_noise_draws < 1) return refuse("validation_noise_draws: must be >= 1");
  if (validation_cases_only && validation.empty())
    return refuse("validation_cases_only: needs validation scenarios to score the candidates on");
  if (!(xtol_rel >= 0.0 && xtol_rel < 1.0)) return refuse("xtol_rel: must lie in [0, 1) (0: by the rig)");
  if (!(polish_min_gain >= 0.0 && polish_min_gain < 1.0))
    return refuse("polish_min_gain: must lie in [0, 1) (0: by the rig)");
  if (design_first_point < 0) return refuse("design_first_point: must be >= 0");
  if (!(std::isfinite(pareto_regret_weight) && pareto_regret_weight >= 0.0))
    return refuse("pareto_regret_weight: must be a finite number >= 0");
  for (std::size_t i = 0; i < warm_starts.size(); ++i)
    if (!warm_starts[i].IsValid(&why)) return refuse("warm_starts[" + std::to_string(i) + "]: " + why);
  for (std::size_t i = 0; i < baselines.size(); ++i)
    if (!baselines[i].IsValid(&why)) return refuse("baselines[" + std::to_string(i) + "]: " + why);
  for (const auto& s : holdout)
    if (!(s.duration_s > 0.0 && std::isfinite(s.duration_s)))
      return refuse("holdout: '" + s.name + "' has no positive duration");
  return true;
}

namespace {

// Validation (TuneOptions::validation): the objective's cases and the validation cases together,
// against the same yardstick. Nothing in it is seen by the search. The basin choice and the final
// choice score the same multi-start ends: each box point is simulated once.
struct Validation {
  Validation(const TuneResult& result, const ObjectiveOptions& objective_options,
             const std::vector<controller::ControllerConfig>& baselines, const TuneOptions& options)
      : objective(result.variants, with_validation(objective_options, options)) {
    objective.set_baselines(baselines.empty() ? objective.evaluate(result.start) : best_per_case(objective, baselines));
  }
  static ObjectiveOptions with_validation(ObjectiveOptions o, const TuneOptions& options) {
    if (options.validation_cases_only) o.scenarios.clear();
    o.scenarios.insert(o.scenarios.end(), options.validation.begin(), options.validation.end());
    if (o.rig == RigMode::noisy) o.noise_draws = std::max(o.noise_draws, options.validation_noise_draws);
    return o;
  }
  double cost(const Parameterisation& p, const std::vector<double>& x) {
    for (const auto& [y, c] : scored)
      if (y == x) return c;
    scored.emplace_back(x, objective.cost(p.to_config(x)));
    return scored.back().second;
  }
  Objective objective;
  std::vector<std::pair<std::vector<double>, double>> scored;
};

// The final choice: the best point in sample, the best of every multi-start local search and
// the refined basin (the end of the stages that followed the basin chosen on validation).
void choose_on_validation(TuneResult& result, TuneSummary& s, const Parameterisation& p, Validation& validation,
                          const std::vector<double>& refined, const std::vector<controller::ControllerConfig>& warm) {
  // The best in sample is scored as itself (it may be a warm start, exact); the others by box point.
  double best = validation.objective.cost(result.best);
  s.chosen = "best in sample";
  s.candidates = 1;
  auto consider = [&](const std::string& name, double cost, const controller::ControllerConfig& config) {
    ++s.candidates;
    if (cost < best) best = cost, s.chosen = name, result.best = config;
  };
  auto consider_point = [&](const std::string& name, const std::vector<double>& x) {
    consider(name, validation.cost(p, x), p.to_config(x));
  };
  for (const auto& st : s.stages)
    if (st.stage.rfind("start-", 0) == 0 && !st.best_x.empty()) consider_point("best of " + st.stage, st.best_x);
  if (!refined.empty() && s.basin != "best in sample") consider_point("refined " + s.basin, refined);
  // The warm starts as themselves: a search that found nothing better on the cases it was not
  // tuned on returns the controller it started from, not a point that is only better in sample.
  for (std::size_t k = 0; k < warm.size(); ++k)
    consider("warm start " + std::to_string(k + 1), validation.objective.cost(warm[k]), warm[k]);
  s.validation_cost = best;
  result.best_vector = p.to_vector(result.best);
}

// With a validation set, the basin the later stages refine: the multi-start end with the lowest
// cost over the in-sample and validation cases (else the best in sample). Without it, the scales,
// breakpoints and polish would only ever refine the in-sample best, and a basin chosen afterwards
// on validation would keep the uniform breakpoints it started with.
struct Basin {
  std::vector<double> x;
  double cost = 0.0;  // in sample
};
Basin basin_to_refine(Search& search, const std::vector<StageReport>& stages, Validation* validation,
                      std::string* name) {
  *name = "best in sample";
  Basin from{search.best_x, search.best_cost};
  if (!validation) return from;
  double best = validation->cost(search.parameterisation, from.x);
  for (const auto& st : stages) {
    if (st.stage.rfind("start-", 0) != 0 || st.best_x.empty()) continue;
    const double c = validation->cost(search.parameterisation, st.best_x);
    if (c < best) best = c, from = {st.best_x, st.stage_cost}, *name = st.stage;
  }
  return from;
}

// The local stages after the start points: multi-start on the core coordinates, then scales,
// breakpoints and a polish of everything from the basin to refine, restarted while it pays.
std::vector<double> local_stages(Search& search, TuneSummary& s, const std::vector<std::vector<double>>& starts,
                                 Validation* validation) {
  std::vector<StageReport>& stages = s.stages;
  const TuneOptions& o = search.options;
  const Parameterisation& p = search.parameterisation;
  std::vector<int> all(static_cast<std::size_t>(p.dimension()));
  for (int i = 0; i < p.dimension(); ++i) all[static_cast<std::size_t>(i)] = i;
  const std::vector<int> core = o.staged ? group_indices(p, {CoordinateGroup::core}) : all;
  const std::vector<int> scales = o.staged ? group_indices(p, {CoordinateGroup::scales}) : std::vector<int>{};
  const std::vector<int> breaks = o.staged ? group_indices(p, {CoordinateGroup::breakpoints}) : std::vector<int>{};
  auto failed = [&] { return !stages.empty() && stages.back().status == Termination::failed; };
  const auto remaining = static_cast<double>(search.left());
  const bool more_stages = core.size() < all.size();
  // Shares of what is left: 40 % to the multi-start (35 % when more stages follow), 15 % each
  // to scales and breakpoints, the rest (at least 30 %) to the polish.
  const double multi_share = more_stages ? 0.35 : 0.5;
  const auto per_start = static_cast<long long>(multi_share * remaining / static_cast<double>(starts.size()));
  for (std::size_t k = 0; k < starts.size() && !failed(); ++k)
    stages.push_back(
        run_stage(search, {"start-" + std::to_string(k + 1), o.local_algorithm, false, core, starts[k],
                           std::max<long long>(per_start, 2LL * static_cast<long long>(core.size()) + 2), 0.1}));
  if (failed()) return {};
  // Each later stage starts where the one before it ended best (its own best, which is the
  // search's best only when the basin is).
  Basin from = basin_to_refine(search, stages, validation, &s.basin);
  auto advance = [&] {
    const StageReport& st = stages.back();
    if (!st.best_x.empty() && st.stage_cost <= from.cost) from = {st.best_x, st.stage_cost};
  };
  for (auto [name, idx] : {std::pair{"scales", &scales}, std::pair{"breakpoints", &breaks}}) {
    if (failed() || idx->empty()) continue;
    stages.push_back(run_stage(
        search, {name, o.local_algorithm, false, *idx, from.x, static_cast<long long>(0.15 * remaining), 0.1}));
    advance();
  }
  // The polish: everything from there, restarted (a fresh trust region often goes further) for
  // as long as a restart improves its start by more than the stopping rule's polish_min_gain
  // and what is left affords a round: twice BOBYQA's interpolation set (2 (2n + 1) evaluations).
  // A round with less cannot build its model and step from it, so it could only end on the
  // budget; the search ends there instead, on the budget all the same (the polish wanted more),
  // and with restarts the evaluations it did not spend go to the next restart.
  const long long round_needs = 2 * (2 * static_cast<long long>(all.size()) + 1);
  const double gain = stopping_rule(o).polish_min_gain;
  for (int round = 0; !failed() && !search.must_stop(); ++round) {
    const double before = from.cost;
    stages.push_back(run_stage(search, {round == 0 ? "polish" : "polish-" + std::to_string(round), o.local_algorithm,
                                        false, all, from.x, search.left(), 0.05}));
    advance();
    if (stages.back().status != Termination::converged || !(from.cost < before * (1.0 - gain))) break;
    if (search.left() < round_needs) {
      search.short_of_budget = true;
      break;
    }
  }
  return from.x;
}

// Scores the warm starts exactly and a design around the best, and returns the distinct best
// `options.starts` points for the local searches.
std::vector<std::vector<double>> start_points(Search& search, const std::vector<controller::ControllerConfig>& warm) {
  const TuneOptions& o = search.options;
  const Parameterisation& p = search.parameterisation;
  std::vector<std::pair<double, std::vector<double>>> scored = {{search.best_cost, search.best_x}};
  search.stage = "warm-start";
  for (const auto& w : warm) {
    if (search.must_stop()) break;
    const std::vector<double> t = p.to_vector(w);
    scored.emplace_back(search.evaluate(t, &w), t);
  }
  std::vector<int> idx = o.staged ? group_indices(p, {CoordinateGroup::core}) : std::vector<int>{};
  if (idx.empty())
    for (int i = 0; i < p.dimension(); ++i) idx.push_back(i);
  const int m = static_cast<int>(idx.size());
  const long long wanted = o.design_points > 0 ? o.design_points : 2LL * (m + 1);
  const long long count =
      std::min<long long>(wanted, static_cast<long long>(0.15 * static_cast<double>(search.left())));
  search.stage = "design";
  const std::vector<double> centre = search.best_x;
  std::vector<std::vector<double>> design =
      kronecker_points(m, static_cast<int>(o.design_first_point + std::max<long long>(count, 0)));
  design.erase(design.begin(), design.begin() + static_cast<std::ptrdiff_t>(o.design_first_point));
  for (const auto& u : design) {
    if (search.must_stop()) break;
    std::vector<double> t = centre;
    for (int j = 0; j < m; ++j) {
      double& v = t[static_cast<std::size_t>(idx[static_cast<std::size_t>(j)])];
      v = std::clamp(v + o.design_radius * (2.0 * u[static_cast<std::size_t>(j)] - 1.0), 0.0, 1.0);
    }
    scored.emplace_back(search.evaluate(t), t);
  }
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::vector<double>> out;
  for (const auto& entry : scored) {
    if (static_cast<int>(out.size()) >= o.starts) break;
    const std::vector<double>& t = entry.second;  // named, not a structured binding: clang 14 cannot capture those
    const bool distinct = std::all_of(out.begin(), out.end(),
                                      [&](const auto& q) { return box_distance(q, t, idx) > 0.25 * o.design_radius; });
    if (distinct) out.push_back(t);
  }
  return out;
}

Termination run_status(const Search& search, const std::vector<StageReport>& stages, std::string* message) {
  for (const auto& st : stages)
    if (st.status == Termination::failed) {
      *message =
          "stage " + st.stage + " (" + st.algorithm + ") failed: " + st.result + "; the best point so far is kept";
      return Termination::failed;
    }
  if (search.interrupted) {
    *message = "stopped by request; the best point so far is kept";
    return Termination::interrupted;
  }
  if (search.out_of_time) {
    *message = "time limit reached; the best point so far is kept";
    return Termination::time_limit;
  }
  if (search.evaluations() >= search.options.budget) return Termination::budget;
  if (search.short_of_budget) {
    *message = "the polish wanted another round and the budget left could not afford one";
    return Termination::budget;
  }
  return Termination::converged;
}

TuneResult tune_once(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty);
TuneResult with_pareto_stage(const plant::Params& plant, const TuneOptions& options,
                             const PlantUncertainty* uncertainty, TuneResult searched);

// Restart k scores the design from point 1000 k of the sequence: points no restart before it saw.
constexpr long long kRestartDesignStride = 1000;

// The same progress stream over every restart: one evaluation count, one budget.
std::function<void(const TuneProgress&)> offset_progress(const TuneOptions& o, long long offset, int restart) {
  if (!o.progress) return {};
  return [&o, offset, restart](const TuneProgress& p) {
    TuneProgress q = p;
    q.stage = "restart-" + std::to_string(restart + 1) + " " + p.stage;
    q.evaluations += offset;
    q.budget = o.budget;
    o.progress(q);
  };
}

// What ended the restarts, the most serious first: a failure, a stop, the clock, a budget.
Termination worst_status(const std::vector<TuneResult>& runs) {
  for (Termination t : {Termination::failed, Termination::interrupted, Termination::time_limit, Termination::budget})
    for (const auto& r : runs)
      if (r.summary.status == t) return t;
  return Termination::converged;
}

// The restarts' results on one objective: the in-sample and validation cases at the first
// restart's noise seed, against the yardstick every restart used (Validation's objective).
std::vector<double> common_costs(const std::vector<TuneResult>& runs, const TuneOptions& options,
                                 const plant::Params& plant) {
  const ObjectiveOptions o = objective_options_on(plant, options);
  Validation common(runs.front(), o, yardstick_baselines(plant, options, o), options);
  std::vector<double> costs;
  for (const auto& r : runs) costs.push_back(common.objective.cost(r.best));
  return costs;
}

// Keeps the restart with the lowest common cost; the others' stages and evaluations join its record.
TuneResult merge_restarts(std::vector<TuneResult> runs, const std::vector<double>& costs) {
  const auto k = static_cast<std::size_t>(std::min_element(costs.begin(), costs.end()) - costs.begin());
  TuneResult out = runs[k];
  TuneSummary& s = out.summary;
  s.stages.clear();
  out.cost_history.clear();
  out.best_history.clear();
  s.time_s = 0.0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (StageReport st : runs[i].summary.stages) {
      st.stage = "restart-" + std::to_string(i + 1) + " " + st.stage;
      s.stages.push_back(std::move(st));
    }
    out.cost_history.insert(out.cost_history.end(), runs[i].cost_history.begin(), runs[i].cost_history.end());
    out.best_history.insert(out.best_history.end(), runs[i].best_history.begin(), runs[i].best_history.end());
    s.time_s += runs[i].summary.time_s;
  }
  s.evaluations = static_cast<long long>(out.cost_history.size());
  s.status = worst_status(runs);
  s.termination = to_string(s.status);
  s.ok = s.status != Termination::failed;
  for (const auto& r : runs)
    if (r.summary.status == s.status && !r.summary.message.empty()) s.message = r.summary.message;
  s.restart_chosen = static_cast<int>(k);
  s.restart_costs = costs;
  return out;
}

// The search and its restarts, without the Pareto stage.
TuneResult search_with_restarts(const plant::Params& plant, const TuneOptions& options,
                                const PlantUncertainty* uncertainty) {
  if (options.restarts == 1) return tune_once(plant, options, uncertainty);
  std::vector<TuneResult> runs;
  long long used = 0;
  double elapsed = 0.0;
  for (int k = 0; k < options.restarts; ++k) {
    TuneOptions o = options;
    o.restarts = 1;
    o.budget = (options.budget - used) / (options.restarts - k);
    o.objective.seed = options.objective.seed + static_cast<std::uint64_t>(k);
    o.design_first_point = options.design_first_point + kRestartDesignStride * k;
    if (options.time_limit_s > 0.0) o.time_limit_s = std::max(options.time_limit_s - elapsed, 1e-9);
    o.progress = offset_progress(options, used, k);
    runs.push_back(tune_once(plant, o, uncertainty));
    used += runs.back().summary.evaluations;
    elapsed += runs.back().summary.time_s;
    const Termination t = runs.back().summary.status;
    if (t == Termination::failed || t == Termination::interrupted || t == Termination::time_limit) break;
  }
  const std::vector<double> costs = common_costs(runs, options, plant);
  return merge_restarts(std::move(runs), costs);
}

}  // namespace

TuneResult tune(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("tune: " + why);
  if (!plant::is_valid(plant, &why)) throw InputError("tune: plant: " + why);
  TuneResult result = search_with_restarts(plant, options, uncertainty);
  if (options.pareto_stage) result = with_pareto_stage(plant, options, uncertainty, std::move(result));
  return result;
}

namespace {

// The optional global stage, then the local searches' start points (warm starts and a design
// around them); none when a stage failed.
std::vector<std::vector<double>> global_stage_and_starts(Search& search, TuneSummary& s, const TuneOptions& options,
                                                         int dimension,
                                                         const std::vector<controller::ControllerConfig>& warm) {
  try {
    if (options.global_algorithm != "none") {
      std::vector<int> all(static_cast<std::size_t>(dimension));
      for (int i = 0; i < dimension; ++i) all[static_cast<std::size_t>(i)] = i;
      const auto budget =
          static_cast<long long>(std::llround(options.global_fraction * static_cast<double>(search.left())));
      s.stages.push_back(run_stage(search, {"global", options.global_algorithm, true, all, search.best_x,
                                            options.local_algorithm == "none" ? search.left() : budget, 0.0}));
    }
    if (s.stages.empty() || s.stages.back().status != Termination::failed) return start_points(search, warm);
  } catch (const std::exception& e) {  // a progress callback outside NLopt
    s.stages.push_back(StageReport{search.stage,
                                   "-",
                                   0,
                                   0,
                                   search.best_cost,
                                   search.best_cost,
                                   0.0,
                                   Termination::failed,
                                   search.callback_error.empty() ? e.what() : search.callback_error,
                                   {}});
  }
  return {};
}

// The start and the result on the held-out set, against the same yardstick as in sample.
void score_holdout(TuneResult& result, const ObjectiveOptions& objective_options,
                   const std::vector<sim::Scenario>& scenarios,
                   const std::vector<controller::ControllerConfig>& baselines) {
  ObjectiveOptions holdout_options = objective_options;
  holdout_options.scenarios = scenarios;
  Objective holdout(result.variants, holdout_options);
  // Scored once: after the Pareto stage the start's held-out episodes are the search's.
  if (result.start_holdout.episodes.empty()) result.start_holdout = holdout.evaluate(result.start);
  holdout.set_baselines(baselines.empty() ? result.start_holdout : best_per_case(holdout, baselines));
  holdout.aggregate(result.start_holdout);
  result.best_holdout = holdout.evaluate(result.best);
  TuneSummary& s = result.summary;
  s.start_holdout_cost = result.start_holdout.cost;
  s.holdout_cost = result.best_holdout.cost;
  s.start_holdout = nominal_episodes(result.start_holdout);
  s.tuned_holdout = nominal_episodes(result.best_holdout);
}

// What the summary says of the run besides its stages and status: the terms, the yardstick,
// the coordinates before and after, the episodes.
void describe_run(TuneResult& result, const TuneOptions& options, const ObjectiveOptions& objective_options,
                  const Parameterisation& parameterisation, int threads, double elapsed_s) {
  TuneSummary& s = result.summary;
  s.termination = to_string(s.status);
  s.ok = s.status != Termination::failed;
  s.controller_kind = controller::kind_name(options.start.kind);
  s.start_terms = controller_terms(result.start);
  s.tuned_terms = controller_terms(result.best);
  s.dimension = parameterisation.dimension();
  s.evaluations = static_cast<long long>(result.cost_history.size());
  s.start_cost = result.start_evaluation.cost;
  s.best_cost = result.best_evaluation.cost;
  s.time_s = elapsed_s;
  s.variants = static_cast<int>(result.variants.size());
  s.scenarios = static_cast<int>(objective_options.scenarios.size());
  s.threads = threads;
  s.aggregate = to_string(objective_options.aggregate);
  s.case_aggregate = to_string(objective_options.case_aggregate);
  if (!options.baselines.empty())
    s.yardstick = "the per-case best of " + std::to_string(options.baselines.size()) + " baseline controllers";
  else if (options.yardstick == Yardstick::reference)
    s.yardstick = "the reference, " + controller_terms(objective_options.reference);
  s.error_metric = to_string(objective_options.error_metric);
  s.normalisation = to_string(objective_options.normalisation);
  const auto start_values = parameterisation.physical_values(result.start);
  const auto tuned_values = parameterisation.physical_values(result.best);
  for (int i = 0; i < s.dimension; ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.parameters.push_back(ParameterReport{parameterisation.coordinates()[k], start_values[k], tuned_values[k]});
  }
  s.start_episodes = nominal_episodes(result.start_evaluation);
  s.tuned_episodes = nominal_episodes(result.best_evaluation);
}

TuneResult tune_once(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty) {
  std::string why;
  if (!plant::is_valid(plant, &why)) throw InputError("tune: plant: " + why);
  controller::ControllerConfig start = options.start;
  set_equivalent_plant(start, plant);  // the model-based term is built from the plant tuned on
  const Parameterisation parameterisation(start, options.parameters);

  TuneResult result;
  PlantUncertainty fallback;
  if (options.robust.variants > 0 && (!uncertainty || uncertainty->empty()))
    fallback = PlantUncertainty::relative(plant, options.robust.relative_std);
  result.variants =
      draw_variants(plant, uncertainty && !uncertainty->empty() ? *uncertainty : fallback, options.robust);
  const ObjectiveOptions objective_options = objective_options_on(plant, options);
  Objective objective(result.variants, objective_options);

  nlopt::srand(static_cast<unsigned long>(options.seed));
  Search search(options, parameterisation, objective);
  TuneSummary& s = result.summary;
  result.start = parameterisation.start();
  // The start is scored first and becomes every case's baseline: a cost of 1 is the start, and
  // a case made worse than the start is what the case aggregate penalises.
  const std::vector<double> x0 = parameterisation.to_vector(result.start);
  result.start_evaluation = objective.evaluate(result.start);
  const std::vector<controller::ControllerConfig> baselines = yardstick_baselines(plant, options, objective_options);
  objective.set_baselines(baselines.empty() ? result.start_evaluation : best_per_case(objective, baselines));
  objective.aggregate(result.start_evaluation);
  try {
    search.record(x0, result.start_evaluation.cost, &result.start);
  } catch (const std::exception& e) {
    s.stages.push_back(StageReport{
        "start", "-", 0, 1, search.best_cost, search.best_cost, 0.0, Termination::failed, search.callback_error, {}});
  }

  std::vector<controller::ControllerConfig> warm;
  for (const auto& w : options.warm_starts)
    if (auto e = embed_controller(w, result.start)) {
      set_equivalent_plant(*e, plant);
      if (e->IsValid(&why)) warm.push_back(*e);
    }
  std::vector<std::vector<double>> starts;
  if (s.stages.empty()) starts = global_stage_and_starts(search, s, options, parameterisation.dimension(), warm);
  std::unique_ptr<Validation> validation;
  std::vector<double> refined;  // the end of the stages that refined the basin
  if (!options.validation.empty())
    validation = std::make_unique<Validation>(result, objective_options, baselines, options);
  if (options.local_algorithm != "none" && !starts.empty() &&
      (s.stages.empty() || s.stages.back().status != Termination::failed))
    refined = local_stages(search, s, starts, validation.get());

  s.status = run_status(search, s.stages, &s.message);
  result.best_vector = search.best_x;
  result.best = search.best_exact ? *search.best_exact : parameterisation.to_config(search.best_x);
  s.best_in_sample_cost = search.best_cost;
  if (validation) choose_on_validation(result, s, parameterisation, *validation, refined, warm);
  result.cost_history = std::move(search.cost_history);
  result.best_history = std::move(search.best_history);
  result.best_evaluation = objective.evaluate(result.best);

  if (!options.holdout.empty()) score_holdout(result, objective_options, options.holdout, baselines);

  describe_run(result, options, objective_options, parameterisation, objective.threads(), search.elapsed());
  return result;
}

// The Pareto stage's result on the objective asked for, with the search's record before it.
TuneResult merge_pareto(const plant::Params& plant, const TuneOptions& options, TuneResult out, TuneResult pareto) {
  // At the noise of the restart the search kept, which its start's costs were scored at.
  ObjectiveOptions objective_options = objective_options_on(plant, options);
  if (out.summary.restart_costs.size() > 1)
    objective_options.seed += static_cast<std::uint64_t>(out.summary.restart_chosen);
  Objective objective(out.variants, objective_options);
  const std::vector<controller::ControllerConfig> baselines = yardstick_baselines(plant, options, objective_options);
  objective.set_baselines(baselines.empty() ? out.start_evaluation : best_per_case(objective, baselines));
  TuneSummary& s = out.summary;
  const TuneSummary& p = pareto.summary;
  out.best = pareto.best;
  out.best_vector = pareto.best_vector;
  out.best_evaluation = objective.evaluate(out.best);
  s.best_cost = out.best_evaluation.cost;
  s.tuned_episodes = nominal_episodes(out.best_evaluation);
  s.tuned_terms = p.tuned_terms;
  for (std::size_t k = 0; k < s.parameters.size() && k < p.parameters.size(); ++k)
    s.parameters[k].tuned = p.parameters[k].tuned;
  if (!options.holdout.empty()) score_holdout(out, objective_options, options.holdout, baselines);
  for (StageReport st : p.stages) {
    st.stage = "pareto " + st.stage;
    s.stages.push_back(std::move(st));
  }
  out.cost_history.insert(out.cost_history.end(), pareto.cost_history.begin(), pareto.cost_history.end());
  out.best_history.insert(out.best_history.end(), pareto.best_history.begin(), pareto.best_history.end());
  s.evaluations += p.evaluations;
  s.time_s += p.time_s;
  s.pareto_evaluations = p.evaluations;
  s.pareto_cost = p.best_cost;
  if (p.status != Termination::converged) {
    s.status = p.status;
    s.termination = to_string(s.status);
    s.ok = s.status != Termination::failed;
    s.message = p.message;
  }
  return out;
}

TuneResult with_pareto_stage(const plant::Params& plant, const TuneOptions& options,
                             const PlantUncertainty* uncertainty, TuneResult searched) {
  const Termination t = searched.summary.status;
  const long long left = options.budget - searched.summary.evaluations;
  if (left < 2 || t == Termination::failed || t == Termination::interrupted || t == Termination::time_limit)
    return searched;
  TuneOptions o = pareto_stage_options(options, searched.best, left);
  if (options.time_limit_s > 0.0) o.time_limit_s = std::max(options.time_limit_s - searched.summary.time_s, 1e-9);
  const long long used = searched.summary.evaluations;
  if (options.progress)
    o.progress = [&options, used](const TuneProgress& q) {
      TuneProgress r = q;
      r.stage = "pareto " + q.stage;
      r.evaluations += used;
      r.budget = options.budget;
      options.progress(r);
    };
  TuneResult pareto = search_with_restarts(plant, o, uncertainty);
  return merge_pareto(plant, options, std::move(searched), std::move(pareto));
}

}  // namespace

TuneOptions pareto_stage_options(const TuneOptions& options, const controller::ControllerConfig& best,
                                 long long budget) {
  TuneOptions o = options;
  o.pareto_stage = false;
  o.start = best;
  o.warm_starts.clear();
  o.baselines = {best};
  o.objective.case_aggregate = CaseAggregate::regret;
  o.objective.regret_weight = options.pareto_regret_weight;
  o.budget = budget;
  if (o.restarts > budget) o.restarts = 1;
  return o;
}

std::vector<SummaryMetric> summary_metrics(const TuneSummary& s) {
  std::vector<SummaryMetric> out = {
      {"", "cost.start", s.start_cost},
      {"", "cost.tuned", s.best_cost},
      {"", "cost.holdout.start", s.start_holdout_cost},
      {"", "cost.holdout.tuned", s.holdout_cost},
      {"", "improvement_pct", s.improvement_pct()},
      {"", "holdout_improvement_pct", s.holdout_improvement_pct()},
      {"", "generalisation_gap_pct", s.generalisation_gap_pct()},
      {"", "evaluations", static_cast<double>(s.evaluations)},
      {"", "cost.validation", s.validation_cost},
      {"", "candidates", static_cast<double>(s.candidates)},
      {"", "time_s", s.time_s},
  };
  if (s.pareto_evaluations > 0) {
    out.push_back({"", "pareto.evaluations", static_cast<double>(s.pareto_evaluations)});
    out.push_back({"", "pareto.cost", s.pareto_cost});
  }
  if (s.restart_costs.size() > 1) {
    out.push_back({"", "restart.kept", static_cast<double>(s.restart_chosen + 1)});
    for (std::size_t k = 0; k < s.restart_costs.size(); ++k)
      out.push_back({"", "restart." + std::to_string(k + 1) + ".cost", s.restart_costs[k]});
  }
  auto add = [&out](const std::string& prefix, const std::vector<EpisodeScore>& episodes) {
    for (const auto& e : episodes)
      for (auto [name, value] :
           {std::pair{"cost", e.cost}, std::pair{"iae_ns", e.metrics.iae_ns}, std::pair{"rmse_n", e.metrics.rmse_n},
            std::pair{"max_abs_n", e.metrics.max_abs_n}, std::pair{"tv_per_s", e.metrics.tv_per_s},
            std::pair{"air_g", e.metrics.air_g}, std::pair{"ok", e.ok ? 1.0 : 0.0}})
        out.push_back(SummaryMetric{e.scenario, prefix + name, value});
  };
  add("in_sample.", s.tuned_episodes);
  add("holdout.", s.tuned_holdout);
  add("start.in_sample.", s.start_episodes);
  add("start.holdout.", s.start_holdout);
  return out;
}

}  // namespace pneuforce::tune
