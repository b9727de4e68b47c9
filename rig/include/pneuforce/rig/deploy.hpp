#pragma once
// A controller deployed to a rig: one deployment run per scenario in the run database, with
// every sample, the scenario metrics, the loop's timing statistics, lineage to the tuning run
// the controller came from, and the sim-to-real gap (what the model the tuning used predicted
// for this controller, next to what the rig did). A controller whose configuration breaks
// the rig's envelope (its period, a reference beyond the force limits, or a run the model
// predicts to cross a limit) is refused before anything is created or any valve moves.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"
#include "pneuforce/rig/loop.hpp"
#include "pneuforce/rig/rig_config.hpp"
#include "pneuforce/sim/metrics.hpp"

namespace pneuforce::rig {

struct DeployOptions {
  std::string controller;          // RUN_ID (a tuning run), FILE.toml, pi, smc or smfc
  std::string rig = "sim";         // backend: sim or comedi
  std::string rig_config;          // rig TOML ("" = the built-in simulated rig; comedi needs one)
  std::vector<std::string> scenarios;  // names (all, cycloid, sine-low, ...); or
  std::string reference_csv;       // a reference t,f_ref
  double payload_kg = -1.0;        // < 0: the scenario's
  Pace pace = Pace::realtime;
  bool dry_run = false;            // sensors read and recorded, valves held safe
  bool realtime_scheduling = true; // mlockall + SCHED_FIFO when permitted (realtime pace)
  // The model's prediction of each scenario must stay inside the rig's limits, or the
  // deployment is refused; this skips that check (the supervisor still trips on the rig).
  bool skip_prediction_check = false;

  bool IsValid(std::string* error) const;
};

struct GapItem {
  std::string key;
  double predicted = 0.0, achieved = 0.0;
};

struct DeploySummary {
  std::string run_id, scenario, rig_name, backend;
  std::string controller_kind, controller_source, tuning_run_id;
  std::string plant_source;        // where the predicting model came from
  Pace pace = Pace::realtime;
  bool dry_run = false;
  db::RunStatus status = db::RunStatus::running;
  std::string reason;
  LoopResult loop;
  std::vector<GapItem> gap;        // empty for a dry run
  bool memory_locked = false, fifo = false;
  std::vector<std::string> warnings;
  std::uint64_t samples_committed = 0, samples_dropped = 0;

  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // timing table, metrics, sim-to-real gap
  std::string to_json() const;
};

// Runs every selected scenario in turn (stopping after one that was interrupted by a
// signal). Progress goes to `progress` (nullptr: none). Throws InputError for bad options or
// a refused envelope, before any run is created.
std::vector<DeploySummary> deploy(const DeployOptions& options, db::Store& store, std::FILE* progress);

// The envelope check alone: "" when the controller and reference fit the rig, else why not.
std::string envelope_problem(const RigConfig& rig, double controller_period_s, const sim::Scenario& scenario);

}  // namespace pneuforce::rig
