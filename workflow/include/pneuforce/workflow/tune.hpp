#pragma once
// A tuning as a run: the plant resolved (built-in, file or identification run, with the
// identification's covariance for robust tuning), the controller tuned, the result stored,
// the tuned controller written to files when asked. SIGINT/SIGTERM stop the search and keep
// the best point so far.
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"
#include "pneuforce/tune/tune.hpp"
#include "pneuforce/workflow/sources.hpp"
#include "pneuforce/workflow/termination.hpp"

namespace pneuforce::workflow {

// What the command line chose, before it becomes TuneOptions (tune_options): the names and
// files as given, -1 / empty for "not given".
struct TuneChoices {
  std::string controller = "smfc", start, config, global, local, yardstick;
  std::vector<std::string> scenarios, holdout, validation, warm_starts;
  long long budget = -1;
  int restarts = -1;  // -1: the workflow's default (kRestarts) or the configuration file's
  int robust = -1;
  int noise_draws = -1;  // -1: the configuration file's (or the objective's default, 1)
  double time_limit_s = -1.0;
  std::uint64_t seed = 0;
  bool seed_given = false, controller_given = false, noise = false, ideal = false, no_equivalent = false;
  bool no_pareto_stage = false;
};

// pneuforce tune's independent searches (docs/tuning.md, "Restarts"): with the rig's noise in the
// tuning, one search's result depends on the noise realisation; three restarts at the same
// budget narrowed the held-out spread over seeds (docs/tuning.md, "Evidence ... restarts").
inline constexpr int kRestarts = 3;

// pneuforce tune runs the Pareto stage (TuneOptions::pareto_stage; docs/tuning.md, "Pareto
// stage") unless told not to: on the lab rig it lowered every controller's held-out IAE at the
// same budget ("Evidence (2026-12-22, sixth sitting)").
inline constexpr bool kParetoStage = true;

// The options of `pneuforce tune`: the preset's start and coordinates, one yardstick (the hand-set
// SMFC with equivalent control, docs/tuning.md), the default validation set, kRestarts restarts,
// the Pareto stage, then the configuration file, then the flags. Bad choices throw InputError naming the option.
tune::TuneOptions tune_options(const TuneChoices& choices);

struct TuneRequest {
  std::string plant;                                        // "NAME | FILE.toml | RUN_ID" (resolve_plant)
  tune::TuneOptions options;                                // progress and stop are set by run_tuning
  std::string out_prefix;                                   // PREFIX.toml (+ PREFIX.<system>.fll/.fis); "" = no files
  std::function<void(const tune::TuneProgress&)> progress;  // optional
};

struct TuneOutcome {
  std::string run_id;
  PlantSource plant;
  tune::TuneResult result;
  std::vector<std::string> written;  // files
  Termination termination = Termination::completed;
};

// The stop request of a finished tuning (interrupted or not; a failed search finishes the run failed).
Termination termination_of(const tune::TuneSummary& summary);

// PREFIX.toml deploys; each fuzzy system also goes to PREFIX.<system>.fll and .fis (one SISO
// engine per file, as fuzzylite and MATLAB hold one system per file). PI and SMC have none.
std::vector<std::string> write_tuned_controller(const std::string& prefix, const controller::ControllerConfig& config);

// The outcome as the JSON `pneuforce tune --json` prints: run id, costs in sample and held out,
// the termination, the controller's terms, per scenario the start and tuned metrics.
std::string outcome_json(const TuneOutcome& out);

// `notes` (nullptr: none) gets the start line with the run id.
TuneOutcome run_tuning(db::Store& store, TuneRequest request, std::FILE* notes);

}  // namespace pneuforce::workflow
