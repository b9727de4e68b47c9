// pneuforce tune: tunes a controller on an identified plant (a run of the database or a
// parameter TOML), stores the tuning as a run and writes the tuned controller (docs/tuning.md).
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/export.hpp"
#include "pneuforce/controller/factory.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/config.hpp"
#include "pneuforce/tune/tune.hpp"

namespace pneuforce::app {
namespace {

struct TuneCommandOptions {
  std::string plant, controller = "smfc", start, config, out, db_path, global, local;
  std::vector<std::string> scenarios;
  long long budget = -1;
  int robust = -1;
  double time_limit_s = -1.0;
  std::uint64_t seed = 0;
  bool seed_given = false, controller_given = false, noise = false, ideal = false, json = false, quiet = false;
};

// The plant the tuning runs on, where it came from, and its uncertainty when known.
struct PlantInput {
  plant::Params params;
  std::string source;
  std::string run_id;  // the identification run, when the plant came from the database
  tune::PlantUncertainty uncertainty;
};

// Covariance from the identification's JSON artifact ({"covariance": {"names", "matrix"}}),
// else from its correlation and the parameters' standard errors, else independent errors.
tune::PlantUncertainty uncertainty_of_run(db::Store& store, const std::string& run_id) {
  std::vector<plant::ParamId> ids;
  std::vector<double> std_errors;
  for (const auto& p : store.parameters(run_id))
    if (!p.fixed && p.std_error && *p.std_error > 0.0)
      if (auto id = plant::find_param(p.name)) ids.push_back(*id), std_errors.push_back(*p.std_error);
  tune::PlantUncertainty u = tune::PlantUncertainty::from_std_errors(ids, std_errors);
  const auto doc_artifact = store.artifact(run_id, "identification.json");
  if (!doc_artifact) return u;
  const auto doc = nlohmann::json::parse(doc_artifact->content, nullptr, false);
  for (const char* key : {"covariance", "correlation"}) {
    if (doc.is_discarded() || !doc.contains(key) || !doc[key].is_object()) continue;
    const auto& m = doc[key];
    const auto names = m.value("names", nlohmann::json::array());
    const auto matrix = m.value("matrix", nlohmann::json::array());
    if (!names.is_array() || !matrix.is_array() || matrix.size() != names.size()) continue;
    tune::PlantUncertainty full;
    for (const auto& n : names)
      if (auto id = n.is_string() ? plant::find_param(n.get<std::string>()) : std::nullopt) full.ids.push_back(*id);
    if (full.ids.size() != names.size()) continue;
    const auto n = static_cast<Eigen::Index>(names.size());
    full.covariance.resize(n, n);
    bool ok = true;
    for (Eigen::Index i = 0; i < n && ok; ++i)
      for (Eigen::Index j = 0; j < n && ok; ++j) {
        const auto& v = matrix[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
        ok = v.is_number();
        full.covariance(i, j) = ok ? v.get<double>() : 0.0;
      }
    if (ok && std::string(key) == "correlation") {
      // Scale the correlation by the standard errors; a parameter without one drops out.
      for (Eigen::Index i = 0; i < n && ok; ++i) {
        auto it = std::find(ids.begin(), ids.end(), full.ids[static_cast<std::size_t>(i)]);
        ok = it != ids.end();
        if (ok) full.covariance.row(i) *= std_errors[static_cast<std::size_t>(it - ids.begin())],
                full.covariance.col(i) *= std_errors[static_cast<std::size_t>(it - ids.begin())];
      }
    }
    if (ok && full.IsValid(nullptr)) return full;
  }
  return u;
}

PlantInput resolve_plant(const TuneCommandOptions& o, db::Store* store) {
  PlantInput in;
  std::error_code ec;
  if (std::filesystem::is_regular_file(o.plant, ec) || o.plant.ends_with(".toml")) {
    in.params = plant::load_params_toml(o.plant, plant::reference_params());
    in.source = o.plant;
    return in;
  }
  const auto run = store->find_run(o.plant);
  if (!run) throw InputError("--plant: '" + o.plant + "' is neither a parameter TOML file nor a run id in " + store->path());
  in.run_id = run->id;
  in.source = "run " + run->id;
  for (const char* name : {"plant.toml", "params.toml", "identified.toml"})
    if (auto a = store->artifact(run->id, name)) {
      in.params = plant::params_from_toml_string(a->content, "run " + run->id + " " + name, plant::reference_params());
      in.uncertainty = uncertainty_of_run(*store, run->id);
      return in;
    }
  // No parameter artifact: the run's parameter records over the reference rig.
  const auto records = store->parameters(run->id);
  if (records.empty()) throw InputError("--plant: run " + run->id + " has no plant.toml artifact and no parameters");
  in.params = plant::reference_params();
  for (const auto& p : records) {
    const auto id = plant::find_param(p.name);
    if (!id) throw InputError("--plant: run " + run->id + ": parameter '" + p.name + "' is not a plant parameter");
    in.params[*id] = p.value;
  }
  std::string why;
  if (!plant::is_valid(in.params, &why)) throw InputError("--plant: run " + run->id + ": " + why);
  in.uncertainty = uncertainty_of_run(*store, run->id);
  return in;
}

tune::TuneOptions build_options(const TuneCommandOptions& o) {
  tune::TuneOptions t;
  t.start = o.start.empty() ? controller::builtin_controller_config(o.controller) : controller::load_controller_config(o.start);
  if (!o.start.empty() && o.controller_given && controller::kind_name(t.start.kind) != o.controller)
    throw InputError("--start: " + o.start + " is a " + controller::kind_name(t.start.kind) + " controller, not " + o.controller);
  if (!o.config.empty()) t = tune::load_tune_options(o.config, t);
  if (!o.scenarios.empty()) {
    try {
      t.objective.scenarios = tune::scenarios_by_name(o.scenarios);
    } catch (const InputError& e) {
      throw InputError(std::string("--scenarios: ") + e.what());
    }
  }
  if (o.budget >= 0) t.budget = o.budget;
  if (o.robust >= 0) t.robust.variants = o.robust;
  if (o.time_limit_s >= 0.0) t.time_limit_s = o.time_limit_s;
  if (o.seed_given) t.seed = t.objective.seed = t.robust.seed = o.seed;
  if (o.noise && o.ideal) throw InputError("--noise and --ideal: choose one");
  if (o.noise) t.objective.rig = tune::RigMode::noisy;
  if (o.ideal) t.objective.rig = tune::RigMode::ideal;
  if (!o.global.empty()) t.global_algorithm = o.global;
  if (!o.local.empty()) t.local_algorithm = o.local;
  std::string why;
  if (!t.IsValid(&why)) throw InputError("tune: " + why);
  return t;
}

nlohmann::ordered_json metrics_json(const sim::Metrics& m) {
  nlohmann::ordered_json j;
  for (const auto& [key, value] : m.items()) j[key] = value;
  return j;
}

std::string history_json(const tune::TuneResult& r) {
  nlohmann::ordered_json j;
  j["cost"] = r.cost_history;
  j["best_cost"] = r.best_history;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const auto& s : r.summary.stages)
    stages.push_back({{"stage", s.stage}, {"algorithm", s.algorithm}, {"evaluations", s.evaluations},
                      {"best_cost", s.best_cost}, {"time_s", s.time_s}, {"result", s.result}});
  j["stages"] = stages;
  return j.dump();
}

void store_results(db::Store& store, const std::string& id, const tune::TuneResult& r) {
  const tune::TuneSummary& s = r.summary;
  store.add_artifact(id, {"history.json", "application/json", history_json(r)});
  store.add_artifact(id, {"controller.toml", "application/toml", controller::controller_config_to_toml(r.best)});
  store.add_artifact(id, {"tune-summary.txt", "text/plain", s.FullReport()});
  std::vector<db::ParameterRecord> params;
  for (const auto& p : s.parameters) {
    db::ParameterRecord rec{p.coordinate.name, p.tuned, std::nullopt, std::nullopt, std::nullopt, false, p.coordinate.unit};
    if (p.coordinate.scale == tune::CoordinateScale::linear || p.coordinate.scale == tune::CoordinateScale::log)
      rec.lower = p.coordinate.lower, rec.upper = p.coordinate.upper;
    params.push_back(rec);
  }
  store.add_parameters(id, params);
  // Tuned metrics under the scenario's name, the start controller's under "start:<name>".
  std::vector<db::MetricRecord> metrics{{"", "cost", s.best_cost}, {"", "start_cost", s.start_cost},
                                        {"", "improvement_pct", s.improvement_pct()},
                                        {"", "evaluations", static_cast<double>(s.evaluations)}, {"", "time_s", s.time_s}};
  for (auto [episodes, prefix] : {std::pair{&s.tuned_episodes, ""}, std::pair{&s.start_episodes, "start:"}})
    for (const auto& e : *episodes) {
      const std::string scenario = prefix + e.scenario;
      for (const auto& [key, value] : e.metrics.items()) metrics.push_back({scenario, key, value});
      metrics.push_back({scenario, "cost", e.cost});
    }
  store.add_metrics(id, metrics);
}

void write_text(const std::string& path, const std::string& text, std::vector<std::string>& written) {
  std::ofstream out(path);
  out << text;
  if (!out) throw InputError("--out: cannot write " + path);
  written.push_back(path);
}

// PREFIX.toml deploys; each fuzzy system also goes to PREFIX.<system>.fll and .fis (one SISO
// engine per file, as fuzzylite and MATLAB hold one system per file). PI and SMC have none.
std::vector<std::string> write_outputs(const std::string& prefix, const tune::TuneResult& r) {
  std::vector<std::string> written;
  write_text(prefix + ".toml", controller::controller_config_to_toml(r.best), written);
  for (const auto& system : controller::fuzzy_systems(r.best)) {
    write_text(prefix + "." + system.name + ".fll", controller::to_fll(system), written);
    write_text(prefix + "." + system.name + ".fis", controller::to_fis(system), written);
  }
  return written;
}

void print_progress(const tune::TuneProgress& p) {
  std::fprintf(stderr, "tune: %-6s %6lld/%lld evaluations  best %.6g  elapsed %.1f s  ETA %.1f s\n", p.stage.c_str(),
               p.evaluations, p.budget, p.best_cost, p.elapsed_s, p.eta_s);
}

void run(const TuneCommandOptions& o) {
  std::unique_ptr<db::Store> store = db::Store::open(o.db_path);
  const PlantInput plant = resolve_plant(o, store.get());
  tune::TuneOptions options = build_options(o);

  db::NewRun run;
  run.kind = db::RunKind::tuning;
  run.name = std::string("tune-") + controller::kind_name(options.start.kind);
  auto config = nlohmann::ordered_json::parse(tune::tune_options_to_json(options));
  config["plant"] = plant.source;
  run.config_json = config.dump();
  run.seed = static_cast<std::int64_t>(options.seed);
  const std::string id = store->create_run(run);
  try {
    if (!plant.run_id.empty()) store->add_lineage(id, {{plant.run_id, "plant"}});
    store->add_artifact(id, {"controller-start.toml", "application/toml", controller::controller_config_to_toml(options.start)});
    store->add_artifact(id, {"plant.toml", "application/toml", plant::params_to_toml(plant.params)});

    db::install_stop_handlers();
    std::atomic<bool> stop{false};
    options.stop = &stop;
    auto last = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    options.progress = [&](const tune::TuneProgress& p) {
      if (db::stop_requested()) stop = true;
      const auto now = std::chrono::steady_clock::now();
      if (!o.quiet && (now - last > std::chrono::seconds(1) || p.evaluations == p.budget)) {
        print_progress(p);
        last = now;
      }
    };
    if (!o.quiet)
      std::fprintf(stderr, "tune: %s on %s, %zu scenarios, budget %lld, run %s (Ctrl-C stops and keeps the best)\n",
                   controller::kind_name(options.start.kind), plant.source.c_str(), options.objective.scenarios.size(),
                   options.budget, id.c_str());
    const tune::TuneResult result = tune::tune(plant.params, options, plant.uncertainty.empty() ? nullptr : &plant.uncertainty);
    store_results(*store, id, result);
    const std::vector<std::string> written = o.out.empty() ? std::vector<std::string>{} : write_outputs(o.out, result);
    const bool interrupted = result.summary.termination == "interrupted";
    store->finish_run(id, interrupted ? db::RunStatus::aborted : db::RunStatus::finished,
                      interrupted ? db::stop_reason() + "; best of " + std::to_string(result.summary.evaluations) + " evaluations kept" : "");

    if (o.json) {
      nlohmann::ordered_json j;
      j["run_id"] = id;
      j["controller"] = result.summary.controller_kind;
      j["plant"] = plant.source;
      j["start_cost"] = result.summary.start_cost;
      j["best_cost"] = result.summary.best_cost;
      j["improvement_pct"] = result.summary.improvement_pct();
      j["evaluations"] = result.summary.evaluations;
      j["time_s"] = result.summary.time_s;
      j["termination"] = result.summary.termination;
      j["outputs"] = written;
      nlohmann::ordered_json scen = nlohmann::ordered_json::array();
      for (std::size_t i = 0; i < result.summary.tuned_episodes.size(); ++i)
        scen.push_back({{"scenario", result.summary.tuned_episodes[i].scenario},
                        {"start", metrics_json(result.summary.start_episodes[i].metrics)},
                        {"tuned", metrics_json(result.summary.tuned_episodes[i].metrics)}});
      j["scenarios"] = scen;
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << result.summary.FullReport();
    }
    if (!o.quiet) {
      std::fprintf(stderr, "tune: %s\n", result.summary.BriefReport().c_str());
      for (const auto& w : written) std::fprintf(stderr, "tune: wrote %s\n", w.c_str());
      std::fprintf(stderr, "tune: stored as run %s in %s\n", id.c_str(), store->path().c_str());
    }
    if (interrupted) throw CommandFailed(130, "tune: " + db::stop_reason() + "; the best so far is stored in run " + id);
  } catch (const CommandFailed&) {
    throw;
  } catch (const std::exception& e) {
    if (auto info = store->find_run(id); info && info->status == db::RunStatus::running)
      store->finish_run(id, db::RunStatus::failed, e.what());
    throw;
  }
}

void setup(CLI::App& root) {
  auto o = std::make_shared<TuneCommandOptions>();
  CLI::App* cmd = root.add_subcommand("tune", "Tune a controller on an identified plant with NLopt and store the tuning run");
  cmd->add_option("--plant", o->plant, "Identification run id, or a plant parameter TOML file")->required();
  cmd->add_option("--controller", o->controller, "Controller kind to tune: smfc, pi or smc")
      ->check(CLI::IsMember({"smfc", "pi", "smc"}))->capture_default_str()
      ->each([o](const std::string&) { o->controller_given = true; });
  cmd->add_option("--start", o->start, "Start from this controller TOML (default: the kind's built-in defaults)");
  cmd->add_option("--scenarios", o->scenarios, "Scenarios of the objective (comma separated; default the six reference cases)")
      ->delimiter(',');
  cmd->add_option("--budget", o->budget, "Objective evaluations in all (default 2000)");
  cmd->add_option("--robust", o->robust, "Plant variants drawn from the identification covariance (0: nominal only)");
  cmd->add_option("--time-limit", o->time_limit_s, "Stop after this many seconds, keeping the best (0: none)");
  cmd->add_option("--global", o->global, "Global algorithm: GN_CRS2_LM, GN_ISRES, GN_DIRECT_L, G_MLSL_LDS or none");
  cmd->add_option("--local", o->local, "Local polish: LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD or none");
  cmd->add_flag("--noise", o->noise, "Simulate with the rig's sensor noise and 12-bit converters (seeded)");
  cmd->add_flag("--ideal", o->ideal, "Simulate the plant alone: no valve deadband or lag, exact sensors");
  cmd->add_option("--config", o->config, "Tuning configuration TOML ([search], [objective], [parameters], [robust])");
  cmd->add_option("--out", o->out, "Write the tuned controller to PREFIX.toml (and each fuzzy system to PREFIX.<system>.fll/.fis)");
  cmd->add_option("--seed", o->seed, "Seed of the search, the noise and the robust draws")
      ->each([o](const std::string&) { o->seed_given = true; });
  add_db_option(cmd, &o->db_path);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("tune", setup);

}  // namespace
}  // namespace pneuforce::app
