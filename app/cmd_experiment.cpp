// pneuforce experiment: an identification experiment on the simulated rig under a safe closed
// loop, stored as an experiment run (samples, configuration, the truth it was made from).
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/workflow/experiment.hpp"

namespace pneuforce::app {
namespace {

struct ExperimentCli {
  std::string rig = "sim", design, truth_path, out, db_path, mismatch = "none";
  double duration_s = 20.0, payload_kg = 0.0, noise_scale = 1.0, outlier_fraction = 0.0;
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
};

void run(const ExperimentCli& c) {
  workflow::ExperimentRequest q;
  identify::ExperimentOptions& o = q.options;
  q.rig = c.rig;
  q.truth_path = c.truth_path;
  q.out_csv = c.out;
  o.design = c.design;
  o.duration_s = c.duration_s;
  o.payload_kg = c.payload_kg;
  o.seed = c.seed;
  o.noise_scale = c.noise_scale;
  o.outlier_fraction = c.outlier_fraction;
  o.mismatch = plant::parse_mismatch_or_throw(c.mismatch, "--mismatch");
  o.truth = workflow::parse_sim_rig(c.rig, "--rig");
  if (!c.truth_path.empty()) o.truth = plant::load_params_toml(c.truth_path, o.truth);
  auto store = db::Store::open(c.db_path);
  const workflow::ExperimentOutcome out = workflow::run_experiment(*store, q, c.quiet ? nullptr : stderr);
  const identify::ExperimentResult& r = out.result;
  if (c.json) {
    std::cout << nlohmann::json{{"id", out.run_id},     {"ok", r.ok},         {"failure", r.failure},
                                {"rows", r.log.rows()}, {"design", o.design}, {"out", c.out}}
                     .dump(2)
              << "\n";
  } else {
    std::printf("%s  experiment %s  %zu rows%s%s\n", out.run_id.c_str(), o.design.c_str(), r.log.rows(),
                c.out.empty() ? "" : ("  -> " + c.out).c_str(), r.ok ? "" : ("  FAILED: " + r.failure).c_str());
  }
  if (!r.ok) throw CommandFailed(1, "experiment: " + r.failure + " (stored as failed run " + out.run_id + ")");
}

void setup(CLI::App& root) {
  auto c = std::make_shared<ExperimentCli>();
  CLI::App* cmd = root.add_subcommand(
      "experiment", "Run an identification experiment on the simulated rig and store it as an experiment run");
  cmd->add_option("--rig", c->rig,
                  "Rig to drive: sim (the simulated rig of plant-model.md) or sim:lab (docs/plant.md, simulated rigs)")
      ->capture_default_str();
  std::string designs;
  for (const auto& d : identify::experiment_designs()) designs += (designs.empty() ? "" : ", ") + d;
  cmd->add_option("--design", c->design, "Excitation: " + designs + " (docs/identification.md)")->required();
  cmd->add_option("--duration", c->duration_s, "Length, s")->capture_default_str();
  cmd->add_option("--payload", c->payload_kg, "Payload on the piston, kg")->capture_default_str();
  cmd->add_option("--seed", c->seed, "Noise and design seed")->capture_default_str();
  cmd->add_option("--truth", c->truth_path,
                  "Plant parameters TOML for the simulated rig (default: the built-in simulated rig, docs/plant.md)");
  cmd->add_option("--noise-scale", c->noise_scale, "Multiplies the sensors' noise (robustness studies)")
      ->capture_default_str();
  cmd->add_option("--outliers", c->outlier_fraction, "Fraction of rows with a corrupted channel (robustness studies)")
      ->capture_default_str();
  std::string mismatches;
  for (const auto& name : plant::mismatch_names()) mismatches += (mismatches.empty() ? "" : ", ") + std::string(name);
  cmd->add_option("--mismatch", c->mismatch,
                  "Physics the model lacks, for robustness studies: " + mismatches + " (docs/identification.md)")
      ->capture_default_str();
  cmd->add_option("--out", c->out, "Also write the rig log (docs/rig-log.md) to this CSV file");
  add_db_option(cmd, &c->db_path);
  add_json_option(cmd, &c->json);
  add_quiet_option(cmd, &c->quiet);
  cmd->callback([c] { run(*c); });
}

const bool registered = register_command("experiment", setup);

}  // namespace
}  // namespace pneuforce::app
