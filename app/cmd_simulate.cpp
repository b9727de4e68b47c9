// pneuforce simulate: the simulated rig in open loop (--input) or closed loop (--controller).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/controller/factory.hpp"
#include "pneuforce/controller/pi.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/episode.hpp"
#include "pneuforce/sim/scenario.hpp"
#include "trace_log.hpp"

namespace pneuforce::app {
namespace {

struct SimulateOptions {
  std::string input, controller, reference, params, out;
  std::vector<std::string> scenarios;
  double payload_kg = -1.0, f0_n = -1.0;
  double kp = -1.0, ki = -1.0;
  bool ideal = false, json = false, quiet = false, no_store = false;
  std::uint64_t seed = 1;
  std::string db_path;
};

// What a simulation was run with, so that `runs compare` can put two of them side by side.
std::string config_json(const SimulateOptions& o) {
  nlohmann::ordered_json c;
  c["mode"] = o.controller.empty() ? "open-loop" : "closed-loop";
  if (!o.controller.empty()) c["controller"] = o.controller;
  if (!o.input.empty()) c["input"] = o.input;
  if (!o.scenarios.empty()) c["scenarios"] = o.scenarios;
  if (!o.reference.empty()) c["reference"] = o.reference;
  if (!o.params.empty()) c["params"] = o.params;
  if (o.payload_kg >= 0.0) c["payload_kg"] = o.payload_kg;
  if (o.f0_n >= 0.0) c["f0_n"] = o.f0_n;
  if (o.kp >= 0.0) c["kp"] = o.kp;
  if (o.ki >= 0.0) c["ki"] = o.ki;
  c["ideal"] = o.ideal;
  c["seed"] = o.seed;
  return c.dump();
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The simulation as a run of the database: opened before the first episode (so that an
// interrupted one is recorded as aborted), finished with the metrics of every scenario.
class SimulationRecord {
 public:
  explicit SimulationRecord(const SimulateOptions& o) : o_(o) {}

  // Called once the inputs are known to be good, right before the first episode.
  void begin() {
    const SimulateOptions& o = o_;
    if (o.no_store) return;
    store_ = db::Store::open(o.db_path);
    db::NewRun run;
    run.kind = db::RunKind::simulation;
    run.name = o.controller.empty() ? "open-loop" : std::filesystem::path(o.controller).stem().string();
    run.config_json = config_json(o);
    run.seed = static_cast<std::int64_t>(o.seed);
    id_ = store_->create_run(run);
    if (!o.controller.empty() && std::filesystem::is_regular_file(o.controller))
      store_->add_artifact(id_, {"controller.toml", "application/toml", file_text(o.controller)});
    if (!o.params.empty()) store_->add_artifact(id_, {"params.toml", "application/toml", file_text(o.params)});
    db::install_stop_handlers();
  }

  void episode(const std::string& scenario, const sim::EpisodeResult& r) {
    if (!store_) return;
    std::vector<db::MetricRecord> metrics;
    for (const auto& [key, value] : r.metrics.items()) metrics.push_back({scenario, key, value});
    store_->add_metrics(id_, metrics);
    if (!r.ok) failures_ += (failures_.empty() ? "" : "; ") + scenario + ": " + r.failure;
  }

  // Stops between episodes when SIGINT/SIGTERM came.
  void check_stop() {
    if (!db::stop_requested()) return;
    if (store_ && !done_) db::abort_run_on_stop(*store_, id_, nullptr);
    done_ = true;
    throw CommandFailed(130, "simulate: " + db::stop_reason() + (store_ ? "; run " + id_ + " marked aborted" : ""));
  }

  void samples(const db::RigLog& log) {
    if (store_) store_->add_samples(id_, log);
  }

  void finish() {
    if (!store_ || done_) return;
    store_->finish_run(id_, failures_.empty() ? db::RunStatus::finished : db::RunStatus::failed, failures_);
    done_ = true;
    if (!o_.quiet) std::fprintf(stderr, "simulate: stored as run %s in %s\n", id_.c_str(), o_.db_path.c_str());
  }

  // An error after begin(): the run ends failed with it rather than left running.
  void fail(const std::string& reason) {
    if (!store_ || done_) return;
    done_ = true;
    try {
      store_->finish_run(id_, db::RunStatus::failed, reason);
    } catch (const std::exception&) {
      // The store closes the run as aborted on destruction.
    }
  }

 private:
  const SimulateOptions& o_;
  std::unique_ptr<db::Store> store_;
  std::string id_;
  std::string failures_;
  bool done_ = false;
};

std::vector<sim::Scenario> selected_scenarios(const SimulateOptions& o) {
  std::vector<sim::Scenario> out;
  if (!o.reference.empty()) {
    out.push_back(sim::scenario_from_csv(o.reference, o.f0_n >= 0.0 ? o.f0_n : 0.0,
                                         o.payload_kg >= 0.0 ? o.payload_kg : 0.0));
  }
  for (const auto& name : o.scenarios) {
    if (name == "all") {
      for (auto& s : sim::reference_scenarios()) out.push_back(s);
      continue;
    }
    auto s = sim::find_scenario(name);
    if (!s) throw InputError("--scenario: unknown scenario '" + name + "' (expected all, cycloid, sine-low, sine-high, multisine, sine-<F>hz, optionally with -p<kg>)");
    out.push_back(*s);
  }
  for (auto& s : out)
    if (o.payload_kg >= 0.0) s.payload_kg = o.payload_kg;
  return out;
}

std::unique_ptr<controller::Controller> build_controller(const SimulateOptions& o) {
  if (o.kp >= 0.0 || o.ki >= 0.0) {
    if (o.controller != "pi") throw InputError("--kp/--ki: only with --controller pi");
    controller::PiConfig config;
    if (o.kp >= 0.0) config.kp = o.kp;
    if (o.ki >= 0.0) config.ki = o.ki;
    return std::make_unique<controller::PiController>(config);
  }
  return controller::make_controller(o.controller);
}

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

void simulate(const SimulateOptions& o, SimulationRecord& record) {
  if (o.input.empty() == o.controller.empty())
    throw InputError("simulate: give exactly one of --input FILE.csv (open loop) or --controller NAME|FILE.toml (closed loop)");
  plant::Params truth = plant::simulated_rig_params();
  if (!o.params.empty()) truth = plant::load_params_toml(o.params, truth);
  sim::EpisodeOptions options;
  options.rig.ideal = o.ideal;
  options.rig.seed = o.seed;

  std::vector<std::pair<std::string, sim::EpisodeResult>> results;
  bool closed_loop = !o.controller.empty();
  std::string controller_kind;
  if (closed_loop) {
    auto scenarios = selected_scenarios(o);
    if (scenarios.empty()) throw InputError("simulate: --controller needs --scenario NAME (or all) or --reference FILE.csv");
    if (!o.out.empty() && scenarios.size() != 1) throw InputError("--out: needs exactly one scenario");
    // One episode's trace is the run's samples; several scenarios store their metrics only.
    options.record = scenarios.size() == 1 && (!o.out.empty() || !o.no_store);
    auto prototype = build_controller(o);
    controller_kind = prototype->kind();
    record.begin();
    for (const auto& s : scenarios) {
      if (!o.quiet) std::fprintf(stderr, "simulate: %s with %s\n", s.name.c_str(), controller_kind.c_str());
      auto c = prototype->clone();
      results.emplace_back(s.name, sim::run_closed_loop(truth, *c, s, options, o.f0_n));
      record.episode(s.name, results.back().second);
      record.check_stop();
    }
  } else {
    if (!o.scenarios.empty() || !o.reference.empty()) throw InputError("--input: open loop takes no --scenario or --reference");
    if (o.payload_kg >= 0.0) truth[plant::ParamId::payload_kg] = o.payload_kg;
    const auto input = sim::open_loop_input_from_csv(o.input);
    options.record = !o.out.empty() || !o.no_store;
    record.begin();
    results.emplace_back("open-loop", sim::run_open_loop(truth, input, options, o.f0_n >= 0.0 ? o.f0_n : 50.0));
    record.episode("open-loop", results.back().second);
    record.check_stop();
  }

  if (options.record) {
    plant::Params logged = truth;
    if (closed_loop) logged[plant::ParamId::payload_kg] = selected_scenarios(o).front().payload_kg;
    auto log = trace_to_rig_log(results.front().second.trace, logged, options.rig.period_s,
                                o.ideal ? "reference-sim-ideal" : "reference-sim", closed_loop, closed_loop);
    log.set_meta("seed", std::to_string(o.seed));
    if (closed_loop) {
      log.set_meta("controller", controller_kind);
      log.set_meta("scenario", results.front().first);
    }
    record.samples(log);
    if (!o.out.empty()) {
      db::write_rig_log(log, o.out);
      if (!o.quiet) std::fprintf(stderr, "simulate: wrote %s (%zu rows)\n", o.out.c_str(), log.rows());
    }
  }
  record.finish();

  if (o.json) {
    nlohmann::json doc = nlohmann::json::array();
    for (const auto& [name, r] : results) {
      nlohmann::json m;
      for (const auto& [key, value] : r.metrics.items()) m[key] = value;
      doc.push_back({{"scenario", name}, {"controller", closed_loop ? controller_kind : "open-loop"},
                     {"ok", r.ok}, {"failure", r.failure}, {"metrics", m}});
    }
    std::cout << doc.dump(2) << "\n";
  } else {
    print_table(results);
  }
  for (const auto& [name, r] : results)
    if (!r.ok) throw CommandFailed(1, "simulate: " + name + ": " + r.failure);
}

void run(const SimulateOptions& o) {
  SimulationRecord record(o);
  try {
    simulate(o, record);
  } catch (const std::exception& e) {
    record.fail(e.what());
    throw;
  }
}

void setup(CLI::App& root) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = root.add_subcommand("simulate", "Run the simulated rig in open or closed loop and print the metrics");
  cmd->add_option("--input", o->input, "Open loop: commands from a CSV file with columns t,u1,u2");
  cmd->add_option("--controller", o->controller, "Closed loop: pi, smc, smfc or a controller TOML file");
  cmd->add_option("--scenario", o->scenarios, "Reference scenario(s): all, cycloid, sine-low, sine-high, multisine, sine-<F>hz, with -p<kg> for a payload");
  cmd->add_option("--reference", o->reference, "Reference from a CSV file with columns t,f_ref");
  cmd->add_option("--params", o->params, "Plant parameters TOML overriding the simulated rig's");
  cmd->add_option("--payload", o->payload_kg, "Payload, kg (default: the scenario's)");
  cmd->add_option("--f0", o->f0_n, "Initial contact force, N (default: the scenario's)");
  cmd->add_option("--kp", o->kp, "PI proportional gain, 1/N (with --controller pi)");
  cmd->add_option("--ki", o->ki, "PI integral gain, 1/(N s) (with --controller pi)");
  cmd->add_flag("--ideal", o->ideal, "No noise, quantization, valve lag or deadband");
  cmd->add_option("--seed", o->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--out", o->out, "Write the rig log (with true states and controller internals) to this CSV file");
  add_db_option(cmd, &o->db_path);
  cmd->add_flag("--no-store", o->no_store, "Do not record the simulation as a run in the database");
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("simulate", setup);

}  // namespace
}  // namespace pneuforce::app
