#pragma once
// A controller deployed to a rig, the hardware side: the checks before any valve moves (the
// controller's period against the rig's, the reference inside the force envelope, the model's
// prediction inside the limits) and one scenario run on a configured backend under the
// supervisor, its samples pushed to a writer. Where the controller, the model and the
// scenarios come from, and how a deployment is stored as runs, is workflow/'s (deploy.hpp
// there), as ros2_control keeps the hardware apart from the orchestration.
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/controller.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/rig/backend.hpp"
#include "pneuforce/rig/loop.hpp"
#include "pneuforce/rig/rig_config.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::rig {

enum class RigBackendKind { sim, comedi };
const char* to_string(RigBackendKind kind);
std::optional<RigBackendKind> parse_rig_backend(std::string_view text);

struct DeployOptions {
  controller::ControllerConfig controller;  // resolved (workflow::resolve_controller)
  RigBackendKind rig = RigBackendKind::sim;
  std::string rig_config;  // rig TOML ("" = the built-in simulated rig; comedi needs one)
  std::string sim_rig;     // a named simulated rig (plant::sim_rig_names()); "" = the default
  Pace pace = Pace::realtime;
  bool dry_run = false;             // sensors read and recorded, valves held safe
  bool realtime_scheduling = true;  // mlockall + SCHED_FIFO when permitted (realtime pace)
  // The model's prediction of each scenario must stay inside the rig's limits, or the
  // deployment is refused; this skips that check (the supervisor still trips on the rig).
  bool skip_prediction_check = false;

  bool IsValid(std::string* error) const;
};

// How a scenario's run on the rig ended.
enum class DeployEnd {
  finished,     // the scenario ran to its end and ramped out
  tripped,      // the supervisor stopped it (a limit, a sensor, the card, overruns)
  interrupted,  // SIGINT/SIGTERM stopped it
};
const char* to_string(DeployEnd end);
std::optional<DeployEnd> parse_deploy_end(std::string_view text);

struct GapItem {
  std::string key;
  double predicted = 0.0, achieved = 0.0;
};

struct DeploySummary {
  std::string run_id, scenario, rig_name, backend;
  std::string controller_kind, controller_source, tuning_run_id;
  std::string plant_source;  // where the predicting model came from
  Pace pace = Pace::realtime;
  bool dry_run = false;
  db::RunStatus status = db::RunStatus::running;
  DeployEnd end = DeployEnd::finished;
  std::string failure;  // why it did not finish ("" when it did)
  LoopResult loop;
  std::vector<GapItem> gap;  // empty for a dry run
  bool memory_locked = false, fifo = false;
  std::vector<std::string> warnings;
  std::uint64_t samples_committed = 0, samples_dropped = 0;

  std::string BriefReport() const;  // one line
  std::string FullReport() const;   // timing table, metrics, sim-to-real gap
  std::string to_json() const;
};

// Everything checked before the valves move, for every scenario of a deployment.
struct DeployPlan {
  RigConfig rig;
  std::shared_ptr<const controller::Controller> prototype;  // cloned per scenario
  std::vector<sim::Scenario> scenarios;
  std::vector<sim::Metrics> predicted;  // per scenario; empty for a dry run
};

// The rig of a deployment: its file, or the built-in simulated rig; comedi needs a [comedi] table.
RigConfig rig_for(const DeployOptions& options);

// Refuses (InputError "deploy: refused before the valves move: ...") a controller whose period
// is not the rig's, a scenario beyond the force envelope, or one the model (`model`, named
// `model_source` in messages) predicts to cross a limit (unless skip_prediction_check).
DeployPlan plan_deployment(const DeployOptions& options, std::vector<sim::Scenario> scenarios,
                           const plant::Params& model, const std::string& model_source);

// Runs scenario `index` of the plan on `backend` (configured) under a fresh supervisor and a
// clone of the controller, pushing every period's row to `writer` (flushed on return). Fills
// the loop result, the real-time state, the sample counts, the gap to the prediction and the
// end. `loop_started` is called right before the loop starts (may be empty).
void run_scenario(const DeployOptions& options, const DeployPlan& plan, std::size_t index, Backend& backend,
                  db::SampleWriter& writer, std::FILE* progress, DeploySummary* summary,
                  const std::function<void()>& loop_started);

// The envelope check alone: "" when the controller and reference fit the rig, else why not.
std::string envelope_problem(const RigConfig& rig, double controller_period_s, const sim::Scenario& scenario);

}  // namespace pneuforce::rig
