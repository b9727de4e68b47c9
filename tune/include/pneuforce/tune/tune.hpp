#pragma once
// Tuning a controller on a plant model (docs/tuning.md): the controller's unit-box
// parameterisation, the closed-loop objective over scenarios (and plant variants for robust
// tuning), a global NLopt search followed by a local polish. The best point seen is kept
// whatever stops the search (budget, time limit, the stop flag set by Ctrl-C).
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/objective.hpp"
#include "pneuforce/tune/parameterisation.hpp"
#include "pneuforce/tune/robust.hpp"

namespace pneuforce::tune {

struct TuneProgress {
  std::string stage;        // "start", "global", "local"
  long long evaluations = 0;
  long long budget = 0;
  double cost = 0.0;        // of this evaluation
  double best_cost = 0.0;
  double elapsed_s = 0.0;
  double eta_s = 0.0;       // at the current rate, to the budget or the time limit
};

// The algorithms by NLopt name (or the short names crs2, isres, direct-l, mlsl; bobyqa, sbplx,
// neldermead); "none" skips a stage.
std::vector<std::string> global_algorithm_names();
std::vector<std::string> local_algorithm_names();

struct TuneOptions {
  controller::ControllerConfig start = controller::builtin_controller_config("smfc");
  ParameterSelection parameters;
  ObjectiveOptions objective;
  RobustOptions robust;
  std::string global_algorithm = "GN_CRS2_LM";
  std::string local_algorithm = "LN_BOBYQA";
  long long budget = 2000;         // objective evaluations in all (the start's included)
  double global_fraction = 0.75;   // of the budget for the global stage
  double time_limit_s = 0.0;       // 0: none
  std::uint64_t seed = 1;          // nlopt::srand; the robust draws and the noise have their own
  std::function<void(const TuneProgress&)> progress;  // after every evaluation (optional)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to stop and keep the best

  bool IsValid(std::string* error) const;
};

struct StageReport {
  std::string stage;        // "global", "local"
  std::string algorithm;
  long long evaluations = 0;
  double best_cost = 0.0;   // after the stage
  double time_s = 0.0;
  std::string result;       // NLopt's result or the exception that ended the stage
};

struct ParameterReport {
  Coordinate coordinate;
  double start = 0.0, tuned = 0.0;  // physical values (b1, b2, gain_min, ...)
};

struct TuneSummary {
  bool ok = false;
  std::string message;             // why not ok, or the termination
  std::string termination;         // "budget", "time limit", "interrupted", "converged"
  std::string controller_kind;
  int dimension = 0;
  long long evaluations = 0;
  double start_cost = 0.0, best_cost = 0.0;
  double time_s = 0.0;
  int variants = 1, scenarios = 0, threads = 1;
  std::string aggregate, error_metric, normalisation;
  std::vector<StageReport> stages;
  std::vector<ParameterReport> parameters;
  std::vector<EpisodeScore> start_episodes, tuned_episodes;  // on the nominal plant

  double improvement_pct() const { return start_cost > 0.0 ? 100.0 * (1.0 - best_cost / start_cost) : 0.0; }
  std::string BriefReport() const;
  std::string FullReport() const;
};

struct TuneResult {
  controller::ControllerConfig start, best;
  std::vector<double> best_vector;
  std::vector<double> cost_history;       // cost of each evaluation, in order
  std::vector<double> best_history;       // best cost after each evaluation
  std::vector<PlantVariant> variants;     // the plants the objective used (nominal first)
  Evaluation start_evaluation, best_evaluation;
  TuneSummary summary;
};

// Tunes options.start on `plant` (the identified model). `uncertainty` feeds robust draws
// (options.robust.variants > 0); without it, options.robust.relative_std is used. Bad options
// throw InputError; an interrupted or time-limited search returns its best so far.
TuneResult tune(const plant::Params& plant, const TuneOptions& options, const PlantUncertainty* uncertainty = nullptr);

}  // namespace pneuforce::tune
