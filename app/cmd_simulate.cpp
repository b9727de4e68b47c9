// pneuforce simulate: the simulated rig in open loop (--input) or closed loop (--controller).
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/workflow/simulate.hpp"

namespace pneuforce::app {
namespace {

struct SimulateOptions {
  workflow::SimulateRequest request;
  bool json = false, quiet = false, no_store = false;
};

void print_table(const std::vector<std::pair<std::string, sim::EpisodeResult>>& results) {
  std::printf("%-16s", "scenario");
  for (const auto& key : sim::Metrics::keys()) std::printf(" %11s", key.c_str());
  std::printf("\n");
  for (const auto& [name, r] : results) {
    std::printf("%-16s", name.c_str());
    for (const auto& [key, value] : r.metrics.items()) std::printf(" %11.4g", value);
    if (!r.ok) std::printf("  FAILED: %s", r.failure.c_str());
    std::printf("\n");
  }
}

void run(const SimulateOptions& o) {
  workflow::SimulateRequest q = o.request;
  if (o.no_store) q.db_path.clear();
  const workflow::SimulateOutcome out = workflow::run_simulation(q, o.quiet ? nullptr : stderr);
  if (out.termination == workflow::Termination::interrupted)
    throw CommandFailed(
        130, "simulate: " + db::stop_reason() + (out.run_id.empty() ? "" : "; run " + out.run_id + " marked aborted"));
  if (!o.quiet && !q.out_csv.empty() && out.rows_written)
    std::fprintf(stderr, "simulate: wrote %s (%zu rows)\n", q.out_csv.c_str(), out.rows_written);
  if (!o.quiet && !out.run_id.empty())
    std::fprintf(stderr, "simulate: stored as run %s in %s\n", out.run_id.c_str(), q.db_path.c_str());
  if (o.json) {
    nlohmann::json doc = nlohmann::json::array();
    for (const auto& [name, r] : out.results) {
      nlohmann::json m;
      for (const auto& [key, value] : r.metrics.items()) m[key] = value;
      doc.push_back({{"scenario", name},
                     {"controller", out.closed_loop ? out.controller_kind : "open-loop"},
                     {"ok", r.ok},
                     {"failure", r.failure},
                     {"metrics", m}});
    }
    std::cout << doc.dump(2) << "\n";
  } else {
    print_table(out.results);
  }
  for (const auto& [name, r] : out.results)
    if (!r.ok) throw CommandFailed(1, "simulate: " + name + ": " + r.failure);
}

void setup(CLI::App& root) {
  auto opt = std::make_shared<SimulateOptions>();
  workflow::SimulateRequest* o = &opt->request;
  CLI::App* cmd = root.add_subcommand("simulate", "Run the simulated rig in open or closed loop and print the metrics");
  cmd->add_option("--input", o->input_csv, "Open loop: commands from a CSV file with columns t,u1,u2");
  cmd->add_option("--controller", o->controller, "Closed loop: pi, smc, smfc or a controller TOML file");
  cmd->add_option(
      "--scenario", o->scenarios,
      "Reference scenario(s): all, cycloid, sine-low, sine-high, multisine, sine-<F>hz, with -p<kg> for a payload");
  cmd->add_option("--reference", o->reference_csv, "Reference from a CSV file with columns t,f_ref");
  cmd->add_option("--params", o->params_path, "Plant parameters TOML overriding the simulated rig's");
  cmd->add_option("--payload", o->payload_kg, "Payload, kg (default: the scenario's)");
  cmd->add_option("--f0", o->f0_n, "Initial contact force, N (default: the scenario's)");
  cmd->add_option("--kp", o->kp, "PI proportional gain, 1/N (with --controller pi)");
  cmd->add_option("--ki", o->ki, "PI integral gain, 1/(N s) (with --controller pi)");
  cmd->add_flag("--ideal", o->ideal, "No noise, quantization, valve lag or deadband");
  cmd->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--out", o->out_csv,
                  "Write the rig log (with true states and controller internals) to this CSV file");
  add_db_option(cmd, &o->db_path);
  cmd->add_flag("--no-store", opt->no_store, "Do not record the simulation as a run in the database");
  add_json_option(cmd, &opt->json);
  add_quiet_option(cmd, &opt->quiet);
  cmd->callback([opt] { run(*opt); });
}

const bool registered = register_command("simulate", setup);

}  // namespace
}  // namespace pneuforce::app
