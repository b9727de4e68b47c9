// pneuforce experiment: an identification experiment on the simulated rig under a safe closed
// loop, stored as an experiment run (samples, configuration, the truth it was made from).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::app {
namespace {

struct ExperimentCli {
  std::string rig = "sim", design, truth_path, out, db_path;
  double duration_s = 20.0, payload_kg = 0.0, noise_scale = 1.0, outlier_fraction = 0.0;
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
};

nlohmann::json config_json(const ExperimentCli& c, const identify::ExperimentOptions& o) {
  nlohmann::json truth = nlohmann::json::object();
  for (const auto& row : plant::param_table()) truth[std::string(row.name)] = o.truth[row.id];
  return {{"rig", c.rig}, {"design", o.design}, {"description", identify::describe_design(o.design)},
          {"duration_s", o.duration_s}, {"payload_kg", o.payload_kg}, {"seed", o.seed},
          {"noise_scale", o.noise_scale}, {"outlier_fraction", o.outlier_fraction},
          {"truth_file", c.truth_path}, {"truth", truth}};
}

void run(const ExperimentCli& c) {
  if (c.rig != "sim")
    throw InputError("--rig: '" + c.rig + "' is not a rig this command drives (expected sim; logs from a real rig come in with `pneuforce import`)");
  identify::ExperimentOptions o;
  o.design = c.design;
  o.duration_s = c.duration_s;
  o.payload_kg = c.payload_kg;
  o.seed = c.seed;
  o.noise_scale = c.noise_scale;
  o.outlier_fraction = c.outlier_fraction;
  if (!c.truth_path.empty()) o.truth = plant::load_params_toml(c.truth_path, o.truth);
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);

  auto store = db::Store::open(c.db_path);
  db::NewRun nr;
  nr.kind = db::RunKind::experiment;
  nr.name = "experiment " + o.design + (o.payload_kg > 0.0 ? " p" + std::to_string(o.payload_kg).substr(0, 4) : "");
  nr.config_json = config_json(c, o).dump();
  nr.seed = static_cast<std::int64_t>(o.seed);
  nr.notes = identify::describe_design(o.design);
  const std::string id = store->create_run(nr);
  if (!c.quiet) std::fprintf(stderr, "experiment: run %s: %s, %.1f s, payload %.2f kg, seed %llu\n", id.c_str(),
                             o.design.c_str(), o.duration_s, o.payload_kg, static_cast<unsigned long long>(o.seed));
  identify::ExperimentResult r;
  try {
    r = identify::run_experiment(o);
    r.log.set_meta("run_id", id);
    store->add_samples(id, r.log);
    std::vector<db::ParameterRecord> truth;
    for (const auto& row : plant::param_table())
      truth.push_back({std::string(row.name), o.truth[row.id], row.lower, row.upper, std::nullopt, true, std::string(row.unit)});
    store->add_parameters(id, truth);
    if (!c.out.empty()) db::write_rig_log(r.log, c.out);
  } catch (const std::exception& e) {
    store->finish_run(id, db::RunStatus::failed, e.what());
    throw;
  }
  store->finish_run(id, r.ok ? db::RunStatus::finished : db::RunStatus::failed, r.failure);
  if (c.json) {
    std::cout << nlohmann::json{{"id", id}, {"ok", r.ok}, {"failure", r.failure}, {"rows", r.log.rows()},
                                {"design", o.design}, {"out", c.out}}.dump(2) << "\n";
  } else {
    std::printf("%s  experiment %s  %zu rows%s%s\n", id.c_str(), o.design.c_str(), r.log.rows(),
                c.out.empty() ? "" : ("  -> " + c.out).c_str(), r.ok ? "" : ("  FAILED: " + r.failure).c_str());
  }
  if (!r.ok) throw CommandFailed(1, "experiment: " + r.failure + " (stored as failed run " + id + ")");
}

void setup(CLI::App& root) {
  auto c = std::make_shared<ExperimentCli>();
  CLI::App* cmd = root.add_subcommand("experiment", "Run an identification experiment on the simulated rig and store it as an experiment run");
  cmd->add_option("--rig", c->rig, "Rig to drive (sim: the simulated rig of plant-model.md)")->capture_default_str();
  std::string designs;
  for (const auto& d : identify::experiment_designs()) designs += (designs.empty() ? "" : ", ") + d;
  cmd->add_option("--design", c->design, "Excitation: " + designs + " (docs/identification.md)")->required();
  cmd->add_option("--duration", c->duration_s, "Length, s")->capture_default_str();
  cmd->add_option("--payload", c->payload_kg, "Payload on the piston, kg")->capture_default_str();
  cmd->add_option("--seed", c->seed, "Noise and design seed")->capture_default_str();
  cmd->add_option("--truth", c->truth_path, "Plant parameters TOML for the simulated rig (default: the spec's simulated rig)");
  cmd->add_option("--noise-scale", c->noise_scale, "Multiplies the sensors' noise (robustness studies)")->capture_default_str();
  cmd->add_option("--outliers", c->outlier_fraction, "Fraction of rows with a corrupted channel (robustness studies)")->capture_default_str();
  cmd->add_option("--out", c->out, "Also write the rig log (rig-log.md) to this CSV file");
  add_db_option(cmd, &c->db_path);
  add_json_option(cmd, &c->json);
  add_quiet_option(cmd, &c->quiet);
  cmd->callback([c] { run(*c); });
}

const bool registered = register_command("experiment", setup);

}  // namespace
}  // namespace pneuforce::app
