// pneuforce deploy: a controller on a rig (simulated or a Comedi card) at its control rate,
// safely, one deployment run per scenario with its samples, metrics, timing and the
// sim-to-real gap (workflow/deploy.hpp).
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/deploy.hpp"
#include "pneuforce/workflow/experiment.hpp"

namespace pneuforce::app {
namespace {

struct DeployCli {
  workflow::DeployRequest request;
  std::string rig = "sim", pace = "realtime";
  std::string db_path;
  bool json = false, quiet = false, no_rt = false;
};

void run(DeployCli& cli) {
  const auto pace = rig::pace_from_string(cli.pace);
  if (!pace) throw InputError("--pace: expected realtime or fast, got '" + cli.pace + "'");
  // sim:NAME is the simulated backend on a named rig (workflow::parse_sim_rig refuses others).
  const bool named_sim = cli.rig.rfind("sim:", 0) == 0;
  if (named_sim) {
    workflow::parse_sim_rig(cli.rig, "--rig");
    cli.request.rig.sim_rig = cli.rig.substr(4);
  }
  const auto backend = rig::parse_rig_backend(named_sim ? std::string("sim") : cli.rig);
  if (!backend) throw InputError("--rig: expected sim, sim:lab or comedi, got '" + cli.rig + "'");
  cli.request.rig.pace = *pace;
  cli.request.rig.rig = *backend;
  cli.request.rig.realtime_scheduling = !cli.no_rt;
  std::string why;
  if (!cli.request.IsValid(&why)) throw InputError(why);
  auto store = db::Store::open(cli.db_path);
  const auto summaries = workflow::deploy(cli.request, *store, cli.quiet ? nullptr : stderr);
  if (cli.json) {
    std::cout << "[";
    for (std::size_t i = 0; i < summaries.size(); ++i) std::cout << (i ? ",\n" : "\n") << summaries[i].to_json();
    std::cout << "\n]\n";
  } else {
    for (const auto& s : summaries) std::cout << s.FullReport() << "\n";
  }
  for (const auto& s : summaries)
    if (s.status != db::RunStatus::finished)
      throw CommandFailed(s.end == rig::DeployEnd::interrupted ? 130 : 2,
                          "deploy: run " + s.run_id + " " + db::to_string(s.status) + ": " + s.failure);
}

void setup(CLI::App& root) {
  auto cli = std::make_shared<DeployCli>();
  workflow::DeployRequest& q = cli->request;
  rig::DeployOptions& o = q.rig;
  CLI::App* cmd = root.add_subcommand(
      "deploy", "Run a controller on a rig (simulated or Comedi) in real time, safely, and record it");
  cmd->add_option("--controller", q.controller, "A tuning run id, a controller TOML file, or pi, smc, smfc")
      ->required();
  cmd->add_option("--rig", cli->rig, "Rig backend: sim, sim:NAME (a named simulated rig, e.g. sim:lab) or comedi")
      ->capture_default_str();
  cmd->add_option("--rig-config", o.rig_config,
                  "Rig TOML: period, valves' safe values, limits, Comedi channel map (docs/rig.md)");
  cmd->add_option("--scenario", q.scenarios,
                  "Scenario(s): all, cycloid, sine-low, sine-high, multisine, sine-<F>hz, -p<kg> for a payload");
  cmd->add_option("--reference", q.reference_csv, "Reference from a CSV file with columns t,f_ref");
  cmd->add_option("--payload", q.payload_kg, "Payload, kg (default: the scenario's)");
  cmd->add_option("--pace", cli->pace, "realtime (1 period per period) or fast (no sleeping)")->capture_default_str();
  cmd->add_flag("--dry-run", o.dry_run, "Read and record the sensors with both valves held at their safe values");
  cmd->add_flag("--no-rt", cli->no_rt, "Do not ask for SCHED_FIFO and locked memory");
  cmd->add_flag("--no-prediction-check", o.skip_prediction_check,
                "Deploy even when the model predicts the run crossing a limit (the supervisor still trips)");
  add_db_option(cmd, &cli->db_path);
  add_json_option(cmd, &cli->json);
  add_quiet_option(cmd, &cli->quiet);
  cmd->callback([cli] { run(*cli); });
}

const bool registered = register_command("deploy", setup);

}  // namespace
}  // namespace pneuforce::app
