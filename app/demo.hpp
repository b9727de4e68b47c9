#pragma once
// The demo's chain, on a simulated lab rig unlike the built-in defaults (plant::lab_rig_params):
// identification experiments on that rig, identification (its valve lag and deadband stated as
// known), then identified against true values; each controller tuned with equivalent control
// on the identified model (SMFC, PI, SMC, model-based SMC); every tuned controller and the
// hand-set default SMFC deployed on the rig (the truth) on the six reference cases and on
// held-out references at another payload; a headline table, a verdict and a report. Every step
// is a run in the database made by the same command a user would type (this binary as a
// child), so that the lineage and the numbers are the ones those commands give.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "pneuforce/tune/rank_agreement.hpp"

namespace pneuforce::app {

struct DemoOptions {
  std::string db, out_dir = "pneuforce-demo";
  std::string rig = "sim:lab";  // experiments and deployments (sim:NAME, docs/plant.md)
  // The designs and payloads of the identification evidence (docs/identification.md): the
  // 3 kg random steps make the mass and the friction visible; validation on an unseen payload.
  std::vector<std::pair<std::string, double>> designs{{"multisine", 0.0}, {"random-steps", 3.0}, {"chirp", 0.0}};
  std::pair<std::string, double> validation_design{"multisine", 1.0};
  double experiment_s = 10.0;
  // Evaluations per tuning. 0: pneuforce tune's own defaults (3,000 evaluations in three
  // restarts), where every controller converges (docs/tuning.md, "Evidence (2026-12-22, third
  // sitting)") and what a user's own tuning of the identified plant does; N > 0: one search of
  // N evaluations, quicker and not converged.
  long long budget = 0;
  std::string global_algorithm;  // "" = tune's default
  // Deployed after tuning, never seen by the objective: other shapes at another payload.
  std::vector<std::string> held_out{"sine-1hz-p1.5", "sine-3hz-p1.5", "multisine-p1.5", "smooth-steps-p1.5"};
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
};

// An identified parameter against the rig's truth.
struct ParameterCheck {
  std::string name, unit;
  double truth = 0.0, estimate = 0.0, ci_low = 0.0, ci_high = 0.0;  // ci NaN when not finite
  bool fixed = false;
  double error_pct() const;
  bool covered() const;  // the 95 % interval holds the truth
};

struct Tuning {
  std::string label, preset, run_id;
  double start_cost = 0.0, best_cost = 0.0;
  // On the identified model, from the tuning run's metrics (NaN when absent).
  double improvement_pct = 0.0, holdout_improvement_pct = 0.0;
  double holdout_cost = 0.0;  // the tuned controller's held-out cost on the model (NaN when absent)
  long long evaluations = 0;
  std::string termination;
};

struct Deployment {
  std::string label, source;                          // label in the table; --controller argument
  std::map<std::string, nlohmann::json> by_scenario;  // scenario -> deploy's JSON summary
};

// One controller's line of the headline table (deployed on the rig).
struct Headline {
  std::string label;
  double in_iae_ns = 0.0, in_rmse_n = 0.0;         // summed IAE, mean RMSE over the reference cases
  double out_iae_ns = 0.0, out_rmse_n = 0.0;       // the same over the held-out references
  double tuned_in_pct = 0.0, tuned_out_pct = 0.0;  // what tuning bought over its start (model); NaN: untuned
  double vs_default_out_pct = 0.0;                 // held-out summed IAE against the hand-set default
};

struct DemoResult {
  std::vector<std::string> estimation;  // experiment runs
  std::string validation, identification, report_path, rig;
  std::vector<ParameterCheck> parameters;
  std::vector<Tuning> tunings;
  std::vector<Deployment> deployments;           // the tuned ones, then the hand-set default
  std::vector<std::string> scenarios, held_out;  // in the order deploy ran them
  std::vector<Headline> headline;
  // The tunings' held-out costs on the identified model against the rig's held-out sums, over
  // the tuned rows (the first tunings.size() of headline); the indices are headline rows.
  tune::RankAgreement model_vs_rig;
  std::string verdict;
  double elapsed_s = 0.0;
};

// Throws CommandFailed naming the stage that failed; the runs made so far stay in the database.
DemoResult run_demo(const DemoOptions& options);

}  // namespace pneuforce::app
