#pragma once
// Tuning a controller on a plant model (docs/tuning.md): the controller's unit-box
// parameterisation, the closed-loop objective over scenarios (and plant variants for robust
// tuning), and a search: the start and the warm starts, a low-discrepancy design around the
// best of them, multi-start local searches on the core coordinates, then the scales and ranges,
// the breakpoints and a polish of everything (an optional NLopt global stage first). The best
// point seen is kept whatever stops the search (budget, time limit, the stop flag, a failure).
// A held-out scenario set the objective never sees is scored at the start and at the end.
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/objective.hpp"
#include "pneuforce/tune/parameterisation.hpp"
#include "pneuforce/tune/robust.hpp"

namespace pneuforce::tune {

// What ended a stage or a tuning run.
enum class Termination {
  converged,    // the local method met its tolerance (or could not improve further)
  budget,       // the evaluation budget was used up
  time_limit,   // time_limit_s was reached
  interrupted,  // the stop flag was set (Ctrl-C); the best so far is kept
  failed,       // the optimiser threw (NLopt's message in `result` / `message`)
};
const char* to_string(Termination termination);                       // "converged", "budget", "time_limit", ...
std::optional<Termination> parse_termination(std::string_view name);  // also "time limit"

// What each case's cost is divided by before the cases are combined (docs/tuning.md, "One
// yardstick"):
//   start      the start's cost on that case: the start scores 1, each tuning has its own scale;
//   reference  the objective's reference controller's cost on that case: every controller tuned
//              on one plant minimises the same function (what a comparison needs).
enum class Yardstick { start, reference };
const char* to_string(Yardstick yardstick);  // "start", "reference"
std::optional<Yardstick> parse_yardstick(std::string_view name);

struct TuneProgress {
  std::string stage;  // "start", "design", "start-1", "scales", "breakpoints", "polish", ...
  long long evaluations = 0;
  long long budget = 0;
  double cost = 0.0;  // of this evaluation
  double best_cost = 0.0;
  double elapsed_s = 0.0;
  double eta_s = 0.0;  // at the current rate, to the budget or the time limit
};

// The algorithms by NLopt name (or the short names crs2, isres, direct-l, mlsl; bobyqa, sbplx,
// neldermead); "none" skips a stage.
std::vector<std::string> global_algorithm_names();
std::vector<std::string> local_algorithm_names();

// The default held-out set: sine-1hz, sine-3hz, multisine and smooth-steps at 1.5 kg, a
// payload the six reference cases (0 and 3 kg) do not have.
std::vector<sim::Scenario> default_holdout_scenarios();
// The default validation set (TuneOptions::validation): smooth steps at 0.5 kg (a held force:
// integral action), a multisine and a 1.5 Hz sine at 2.5 kg; neither in sample nor held out.
std::vector<sim::Scenario> default_validation_scenarios();

struct TuneOptions {
  controller::ControllerConfig start = controller::builtin_controller_config("smfc");
  ParameterSelection parameters;
  ObjectiveOptions objective;
  RobustOptions robust;
  // An optional NLopt global stage before the local searches ("none": skipped, the default:
  // in 30 dimensions CRS2's population of 10(n+1) uniform points wastes the budget).
  std::string global_algorithm = "none";
  std::string local_algorithm = "LN_BOBYQA";
  // Objective evaluations in all (the start's included). 3,000: at 2,000 the warm-started SMFC's
  // 33-coordinate polish ended on its budget in 4 of 6 evidence seeds; at 3,000 it converged in
  // all 8 seeds measured (1,737-2,542), and every baseline converges before 1,800
  // (docs/tuning.md, "Evidence (2026-12-22, third sitting)").
  long long budget = 3000;
  double global_fraction = 0.25;  // of the budget for the global stage, when there is one
  // Warm starts: tuned baselines (PI, SMC, another SMFC) embedded in the start's kind (see
  // embed_controller); each is scored exactly, like the start, before the search.
  std::vector<controller::ControllerConfig> warm_starts;
  // The case ratios' denominators. `baselines`, when given, decide: each case's yardstick is the
  // lowest cost any of them has on it (in sample and held out); give every controller of a
  // comparison the same list and they all minimise one function. Otherwise `yardstick` does.
  // Equivalent-control plants (of these, and of the objective's reference) are set to the
  // plant tuned on.
  Yardstick yardstick = Yardstick::start;
  std::vector<controller::ControllerConfig> baselines;
  // Multi-start: design_points low-discrepancy points (0: 2*(core dimension + 1)) within
  // design_radius (box units) of the best warm start are scored; local searches on the core
  // coordinates then run from the `starts` best distinct points (starts >= 1).
  int starts = 3;
  int design_points = 0;
  double design_radius = 0.15;
  // Staged coordinates: core gains first, then scales and ranges, then breakpoints, then all.
  // false: the local searches move every coordinate at once.
  bool staged = true;
  // Independent searches (docs/tuning.md, "Restarts"), each with budget/restarts: restart k
  // simulates with noise seed objective.seed + k and scores its design from point 1000 k of the
  // low-discrepancy sequence. Their results are scored again on one objective (the in-sample and
  // validation cases, noise seed objective.seed) and the lowest is kept. With the rig's noise a
  // single search's basin depends on the noise realisation (measured there); restarts make the
  // result depend on it less.
  int restarts = 1;
  // The Pareto stage (docs/tuning.md, "Pareto stage"): what the search and its restarts left of
  // the budget goes to a second search from their result, whose yardstick is that result (every
  // case starts at 1) and whose cases are aggregated by regret with weight pareto_regret_weight
  // (a case made worse costs 1 + w times its loss). The soft max tunes the worst case and leaves
  // the others wherever that point puts them; this lowers them without giving the worst back.
  // The result is reported on the objective asked for. Skipped when nothing is left, or the
  // search failed, was interrupted or ran out of time.
  bool pareto_stage = false;
  double pareto_regret_weight = 10.0;
  long long design_first_point = 0;  // index of the design's first low-discrepancy point
  // Scored at the start and at the end, never by the search: generalisation (docs/tuning.md,
  // "Held out"). Empty: none. The same plant variants, normalisation and case aggregate.
  std::vector<sim::Scenario> holdout = default_holdout_scenarios();
  // Candidates chosen on a validation set (docs/tuning.md, "Validation"): the best point of each
  // multi-start local search and the best overall are scored on the objective's cases and these
  // together, and the lowest case aggregate over both is the result (the search never sees
  // them; the held-out set, which judges, is never used to choose). Empty: the best in sample.
  std::vector<sim::Scenario> validation;
  // true: the candidates (and the restarts) are scored on the validation cases alone, not on
  // the objective's cases too; a choice that no in-sample fit can sway (docs/tuning.md,
  // "Validation").
  bool validation_cases_only = false;
  // With the rig's noise (objective.rig = noisy): the noise realisations every candidate of the
  // validation choice and of the restarts' common objective is scored on (at least the
  // objective's own noise_draws). A choice between two candidates must not hinge on one
  // realisation: a fixed controller's cost moves by 10 % between them (docs/tuning.md, "Noise
  // draws"). The candidates are few, so the draws cost little.
  int validation_noise_draws = 4;
  // The local searches' stopping rule, on the objective's scale (docs/tuning.md, "Stopping
  // rule"): every local stage ends when its steps fall below xtol_rel (NLopt's relative
  // tolerance; BOBYQA's last trust radius is xtol_rel times the stage's initial step), and the
  // polish is restarted while a round lowers its start's cost by more than polish_min_gain
  // (relative). 0 (the default): by the objective's rig, resolved by stopping_rule(). With the
  // rig's noise (objective.rig = noisy) 3e-3 and 1e-2: a fixed controller's cost moves by about
  // 10 % between noise realisations, so finer steps polish the luck of one realisation and run
  // the baselines out of budget (measured, with what it does not buy: "Evidence (2026-12-22,
  // second sitting)"). Without noise 1e-4 and 1e-4: a deterministic objective keeps paying for
  // fine steps.
  double xtol_rel = 0.0;                              // in [0, 1); 0: by the rig
  double polish_min_gain = 0.0;                       // in [0, 1); 0: by the rig
  double time_limit_s = 0.0;                          // 0: none
  std::uint64_t seed = 1;                             // nlopt::srand; the robust draws and the noise have their own
  std::function<void(const TuneProgress&)> progress;  // after every evaluation (optional)
  const std::atomic<bool>* stop = nullptr;            // set (e.g. by SIGINT) to stop and keep the best

  bool IsValid(std::string* error) const;
};

// The stopping rule tune() uses: TuneOptions::xtol_rel and polish_min_gain, their zeros resolved
// by the objective's rig.
struct StoppingRule {
  double xtol_rel = 1e-4;
  double polish_min_gain = 1e-4;
};
StoppingRule stopping_rule(const TuneOptions& options);

struct StageReport {
  std::string stage;  // "design", "start-1", "core", "scales", "breakpoints", "polish", ...
  std::string algorithm;
  int dimension = 0;  // coordinates moved in this stage
  long long evaluations = 0;
  double best_cost = 0.0;   // after the stage (the best over the whole search)
  double stage_cost = 0.0;  // the best this stage found itself
  double time_s = 0.0;
  Termination status = Termination::converged;
  std::string result;          // NLopt's result ("xtol reached", ...) or, when failed, its message
  std::vector<double> best_x;  // where the stage's best was (box coordinates; empty: none)
};

struct ParameterReport {
  Coordinate coordinate;
  double start = 0.0, tuned = 0.0;  // physical values (b1, b2, gain_min, ...)
};

struct TuneSummary {
  bool ok = false;      // false when the optimiser failed (the best so far is kept)
  std::string message;  // why not ok, or what the termination means
  Termination status = Termination::converged;
  std::string termination;  // to_string(status), for the JSON record
  std::string controller_kind;
  std::string start_terms, tuned_terms;  // which terms the controller has (controller_terms)
  int dimension = 0;
  long long evaluations = 0;
  double start_cost = 0.0, best_cost = 0.0;
  double time_s = 0.0;
  int variants = 1, scenarios = 0, threads = 1;
  std::string aggregate, error_metric, normalisation;
  std::string yardstick = "the start";  // what each case's cost is divided by
  std::vector<StageReport> stages;
  std::vector<ParameterReport> parameters;
  std::string case_aggregate;
  std::vector<EpisodeScore> start_episodes, tuned_episodes;  // on the nominal plant
  // Held out (never seen by the search), same plants and case aggregate; costs relative to the
  // start's held-out episodes, so the start scores 1 there as in sample.
  std::vector<EpisodeScore> start_holdout, tuned_holdout;  // on the nominal plant
  double start_holdout_cost = 0.0, holdout_cost = 0.0;
  // With a validation set: the candidates scored, which one was chosen ("best in sample",
  // "best of start-k", "refined start-k"), and its cost over in-sample + validation.
  int candidates = 0;
  std::string chosen = "best in sample";
  // The basin the scales, breakpoints and polish refined: the multi-start end chosen on
  // validation ("start-k"), or "best in sample" (no validation set, or the best was chosen).
  std::string basin = "best in sample";
  double best_in_sample_cost = 0.0;  // of the best point in sample (= best_cost unless validation chose another)
  double validation_cost = 0.0;
  // With restarts > 1: which restart was kept and every restart's cost on the common objective.
  int restart_chosen = 0;
  std::vector<double> restart_costs;
  // With the Pareto stage: its evaluations and its cost (regret against the search's result:
  // below 1 where it lowered the cases; 0 evaluations: it did not run).
  long long pareto_evaluations = 0;
  double pareto_cost = 0.0;

  double improvement_pct() const { return start_cost > 0.0 ? 100.0 * (1.0 - best_cost / start_cost) : 0.0; }
  double holdout_improvement_pct() const {
    return start_holdout_cost > 0.0 ? 100.0 * (1.0 - holdout_cost / start_holdout_cost) : 0.0;
  }
  // In-sample improvement minus held-out improvement, percentage points (> 0: the tuning
  // generalises less well than the objective says).
  double generalisation_gap_pct() const { return improvement_pct() - holdout_improvement_pct(); }
  std::string BriefReport() const;
  std::string FullReport() const;
};

struct TuneResult {
  controller::ControllerConfig start, best;
  std::vector<double> best_vector;
  // Cost of each evaluation, in order, and the best after it, on the objective each was searched
  // on: the Pareto stage's last, against the search's result (they start again at 1).
  std::vector<double> cost_history;
  std::vector<double> best_history;
  std::vector<PlantVariant> variants;  // the plants the objective used (nominal first)
  Evaluation start_evaluation, best_evaluation;
  Evaluation start_holdout, best_holdout;  // empty when options.holdout is
  TuneSummary summary;
};

// Tunes options.start on `plant` (the identified model). `uncertainty` feeds robust draws
// (options.robust.variants > 0); without it, options.robust.relative_std is used. When the
// start (or a warm start) has equivalent control enabled, its embedded plant is set to `plant`:
// the model-based term is built from the plant being tuned on. Bad options throw InputError;
// an interrupted, time-limited or failed search returns its best so far (summary.status says
// which).
TuneResult tune(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty = nullptr);

// The Pareto stage's options (TuneOptions::pareto_stage): `options` with `best` as the start and
// every case's yardstick, cases by regret with options.pareto_regret_weight, no warm starts,
// `budget` evaluations, and no Pareto stage of its own.
TuneOptions pareto_stage_options(const TuneOptions& options, const controller::ControllerConfig& best,
                                 long long budget);

// The figures of a summary as (scenario, name, value) rows for the run database: scenario ""
// for run-level figures. Names: "cost.start", "cost.tuned", "cost.holdout.start",
// "cost.holdout.tuned", "improvement_pct", "holdout_improvement_pct", "generalisation_gap_pct",
// "evaluations", "time_s", "cost.validation", "candidates", with restarts "restart.kept" and
// "restart.<k>.cost", with the Pareto stage "pareto.evaluations" and "pareto.cost"; per case "in_sample.<metric>" /
// "holdout.<metric>" for the tuned controller and "start.in_sample.<metric>" / "start.holdout.<metric>" for the start,
// metric in cost, iae_ns, rmse_n, max_abs_n, tv_per_s, air_g, ok.
struct SummaryMetric {
  std::string scenario;
  std::string name;
  double value = 0.0;
};
std::vector<SummaryMetric> summary_metrics(const TuneSummary& summary);

}  // namespace pneuforce::tune
