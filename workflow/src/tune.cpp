#include "pneuforce/workflow/tune.hpp"

#include <atomic>
#include <fstream>

#include <nlohmann/json.hpp>

#include "pneuforce/controller/export.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/tune/config.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/lineage.hpp"
#include "pneuforce/workflow/run_scope.hpp"

namespace pneuforce::workflow {

Termination termination_of(const tune::TuneSummary& summary) {
  return summary.status == tune::Termination::interrupted ? Termination::interrupted : Termination::completed;
}

namespace {

std::string history_json(const tune::TuneResult& r) {
  nlohmann::ordered_json j;
  j["cost"] = r.cost_history;
  j["best_cost"] = r.best_history;
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (const auto& s : r.summary.stages)
    stages.push_back({{"stage", s.stage},
                      {"algorithm", s.algorithm},
                      {"evaluations", s.evaluations},
                      {"best_cost", s.best_cost},
                      {"time_s", s.time_s},
                      {"status", tune::to_string(s.status)},
                      {"result", s.result}});
  j["stages"] = stages;
  return j.dump();
}

void store_results(db::Store& store, const std::string& id, const tune::TuneResult& r) {
  const tune::TuneSummary& s = r.summary;
  store.add_artifact(id, {artifact::kTuneHistory, artifact::kJson, history_json(r)});
  store.add_artifact(id, {artifact::kController, artifact::kToml, controller::controller_config_to_toml(r.best)});
  store.add_artifact(id, {artifact::kTuneSummary, artifact::kText, s.FullReport()});
  std::vector<db::ParameterRecord> params;
  for (const auto& p : s.parameters) {
    db::ParameterRecord rec{p.coordinate.name, p.tuned, std::nullopt,     std::nullopt,
                            std::nullopt,      false,   p.coordinate.unit};
    if (p.coordinate.scale == tune::CoordinateScale::linear || p.coordinate.scale == tune::CoordinateScale::log)
      rec.lower = p.coordinate.lower, rec.upper = p.coordinate.upper;
    params.push_back(rec);
  }
  store.add_parameters(id, params);
  // Tuned metrics under the scenario's name, the start controller's under "start:<name>"; the
  // held-out cases (never seen by the search) the same way, under their own scenario names, and
  // the run-level held-out figures (cost.holdout.*, the generalisation gap) from
  // tune::summary_metrics.
  std::vector<db::MetricRecord> metrics{{"", "cost", s.best_cost},
                                        {"", "start_cost", s.start_cost},
                                        {"", "improvement_pct", s.improvement_pct()},
                                        {"", "evaluations", static_cast<double>(s.evaluations)},
                                        {"", "time_s", s.time_s}};
  for (const auto& m : tune::summary_metrics(s))
    if (m.scenario.empty() && (m.name.find("holdout") != std::string::npos || m.name == "generalisation_gap_pct"))
      metrics.push_back({"", m.name, m.value});
  for (auto [episodes, prefix] : {std::pair{&s.tuned_episodes, ""}, std::pair{&s.start_episodes, "start:"},
                                  std::pair{&s.tuned_holdout, ""}, std::pair{&s.start_holdout, "start:"}})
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

db::NewRun new_run(const TuneRequest& q, const PlantSource& plant) {
  db::NewRun run;
  run.kind = db::RunKind::tuning;
  run.name = std::string("tune-") + controller::kind_name(q.options.start.kind);
  auto config = nlohmann::ordered_json::parse(tune::tune_options_to_json(q.options));
  config["plant"] = plant.source;
  run.config_json = config.dump();
  run.seed = static_cast<std::int64_t>(q.options.seed);
  return run;
}

}  // namespace

namespace {

nlohmann::ordered_json metrics_json(const sim::Metrics& m) {
  nlohmann::ordered_json j;
  for (const auto& [key, value] : m.items()) j[key] = value;
  return j;
}

}  // namespace

std::string outcome_json(const TuneOutcome& out) {
  const tune::TuneSummary& s = out.result.summary;
  nlohmann::ordered_json j;
  j["run_id"] = out.run_id;
  j["controller"] = s.controller_kind;
  j["plant"] = out.plant.source;
  j["start_cost"] = s.start_cost;
  j["best_cost"] = s.best_cost;
  j["improvement_pct"] = s.improvement_pct();
  j["evaluations"] = s.evaluations;
  j["time_s"] = s.time_s;
  j["termination"] = tune::to_string(s.status);
  j["terms"] = s.tuned_terms;
  j["holdout_start_cost"] = s.start_holdout_cost;
  j["holdout_cost"] = s.holdout_cost;
  if (s.restart_costs.size() > 1) j["restarts"] = {{"kept", s.restart_chosen + 1}, {"costs", s.restart_costs}};
  j["outputs"] = out.written;
  nlohmann::ordered_json scen = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < s.tuned_episodes.size(); ++i)
    scen.push_back({{"scenario", s.tuned_episodes[i].scenario},
                    {"start", metrics_json(s.start_episodes[i].metrics)},
                    {"tuned", metrics_json(s.tuned_episodes[i].metrics)}});
  j["scenarios"] = scen;
  return j.dump(2);
}

std::vector<std::string> write_tuned_controller(const std::string& prefix, const controller::ControllerConfig& config) {
  std::vector<std::string> written;
  write_text(prefix + ".toml", controller::controller_config_to_toml(config), written);
  for (const auto& system : controller::fuzzy_systems(config)) {
    write_text(prefix + "." + system.name + ".fll", controller::to_fll(system), written);
    write_text(prefix + "." + system.name + ".fis", controller::to_fis(system), written);
  }
  return written;
}

TuneOutcome run_tuning(db::Store& store, TuneRequest q, std::FILE* notes) {
  TuneOutcome out;
  out.plant = resolve_plant(q.plant, &store, "--plant");
  const tune::PlantUncertainty uncertainty =
      out.plant.run_id.empty() ? tune::PlantUncertainty{} : uncertainty_of_run(store, out.plant.run_id);
  RunScope scope(store, new_run(q, out.plant));
  out.run_id = scope.id();
  scope.guard([&] {
    if (!out.plant.run_id.empty()) add_parents(store, scope.id(), {{out.plant.run_id, LineageRole::plant}});
    store.add_artifact(scope.id(), {artifact::kStartController, artifact::kToml,
                                    controller::controller_config_to_toml(q.options.start)});
    store.add_artifact(scope.id(), {artifact::kPlant, artifact::kToml, plant::params_to_toml(out.plant.params)});
    db::install_stop_handlers();
    std::atomic<bool> stop{false};
    q.options.stop = &stop;
    q.options.progress = [&](const tune::TuneProgress& p) {
      if (db::stop_requested()) stop = true;
      if (q.progress) q.progress(p);
    };
    if (notes)
      std::fprintf(notes, "tune: %s on %s, %zu scenarios, budget %lld, run %s (Ctrl-C stops and keeps the best)\n",
                   controller::kind_name(q.options.start.kind), out.plant.source.c_str(),
                   q.options.objective.scenarios.size(), q.options.budget, scope.id().c_str());
    out.result = tune::tune(out.plant.params, q.options, uncertainty.empty() ? nullptr : &uncertainty);
    store_results(store, scope.id(), out.result);
    if (!q.out_prefix.empty()) out.written = write_tuned_controller(q.out_prefix, out.result.best);
  });
  out.termination = termination_of(out.result.summary);
  if (out.result.summary.status == tune::Termination::failed)
    scope.finish(db::RunStatus::failed, "the optimiser failed: " + out.result.summary.message + "; the best of " +
                                            std::to_string(out.result.summary.evaluations) + " evaluations is stored");
  else if (out.termination == Termination::interrupted)
    scope.finish(db::RunStatus::aborted, db::stop_reason() + "; best of " +
                                             std::to_string(out.result.summary.evaluations) + " evaluations kept");
  else
    scope.finish(db::RunStatus::finished);
  return out;
}

}  // namespace pneuforce::workflow
