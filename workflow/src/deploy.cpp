#include "pneuforce/workflow/deploy.hpp"

#include <chrono>
#include <cmath>
#include <ctime>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/file.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/lineage.hpp"
#include "pneuforce/workflow/run_scope.hpp"
#include "pneuforce/workflow/sources.hpp"

namespace pneuforce::workflow {

bool DeployRequest::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (controller.empty()) return refuse("--controller: required (RUN_ID, FILE.toml, pi, smc or smfc)");
  if (scenarios.empty() == reference_csv.empty())
    return refuse("deploy: give --scenario NAME... or --reference FILE.csv (exactly one of them)");
  if (!std::isfinite(payload_kg) || payload_kg > 50.0) return refuse("--payload: expected a mass in [0, 50] kg");
  return rig.IsValid(error);
}

std::vector<sim::Scenario> select_scenarios(const DeployRequest& q) {
  std::vector<sim::Scenario> out;
  if (!q.reference_csv.empty()) {
    sim::Scenario s = sim::scenario_from_csv(q.reference_csv, 0.0, 0.0);
    s.f0_n = std::max(0.0, s.at(0.0).f);  // the simulated rig starts where the reference does
    out.push_back(s);
  }
  try {
    for (auto& s : sim::scenarios_by_name(q.scenarios)) out.push_back(s);
  } catch (const InputError& e) {
    throw InputError(std::string("--scenario: ") + e.what());
  }
  for (auto& s : out)
    if (q.payload_kg >= 0.0) s.payload_kg = q.payload_kg;
  return out;
}

namespace {

struct Context {
  const DeployRequest& request;
  const ControllerSource& controller;
  const PlantSource& model;
  const rig::DeployPlan& plan;
  db::Store& store;
  std::FILE* progress;
};

std::string run_config_json(const Context& x, const sim::Scenario& s) {
  const rig::RigConfig& rig = x.plan.rig;
  const rig::DeployOptions& o = x.request.rig;
  nlohmann::json j = {{"command", "deploy"},
                      {"controller", x.controller.source},
                      {"controller_kind", controller::kind_name(x.controller.config.kind)},
                      {"rig", rig.name},
                      {"backend", rig.backend},
                      {"rig_config", rig.source},
                      {"scenario", s.name},
                      {"duration_s", s.duration_s},
                      {"payload_kg", s.payload_kg},
                      {"pace", rig::pace_name(o.pace)},
                      {"dry_run", o.dry_run},
                      {"period_s", rig.period_s},
                      {"ramp_in_s", rig.ramp_in_s},
                      {"ramp_out_s", rig.ramp_out_s},
                      {"safe", {rig.safe.u1, rig.safe.u2}},
                      {"limits",
                       {{"force_min_n", rig.limits.force_min_n},
                        {"force_max_n", rig.limits.force_max_n},
                        {"p1_max_pa", rig.limits.p1_max_pa},
                        {"p2_max_pa", rig.limits.p2_max_pa},
                        {"command_rate_per_s", rig.limits.command_rate_per_s},
                        {"frozen_periods", rig.limits.frozen_periods},
                        {"max_consecutive_overruns", rig.limits.max_consecutive_overruns}}}};
  if (!x.request.reference_csv.empty()) j["reference_csv"] = x.request.reference_csv;
  return j.dump();
}

std::vector<db::MetricRecord> run_metrics(const rig::DeploySummary& d) {
  std::vector<db::MetricRecord> m;
  auto add = [&](const std::string& key, double value) { m.push_back({d.scenario, key, value}); };
  const rig::LoopTiming& t = d.loop.timing;
  add("periods", static_cast<double>(t.periods));
  add("missed_periods", static_cast<double>(t.missed_periods));
  add("overruns", static_cast<double>(t.overruns));
  add("longest_overrun_run", static_cast<double>(t.longest_overrun_run));
  const std::pair<const char*, const rig::TimingStats*> stats[] = {{"latency", &t.wake_latency},
                                                                   {"compute", &t.compute}};
  for (const auto& [name, s] : stats) {
    if (s->count() == 0) continue;
    const std::string p(name);
    add(p + "_min_us", s->min_s() * 1e6);
    add(p + "_mean_us", s->mean_s() * 1e6);
    add(p + "_p99_us", s->percentile_s(0.99) * 1e6);
    add(p + "_max_us", s->max_s() * 1e6);
  }
  add("samples_dropped", static_cast<double>(d.samples_dropped));
  if (d.dry_run) return m;
  for (const auto& [key, value] : d.loop.metrics.items()) add(key, value);
  for (const rig::GapItem& g : d.gap) {
    add("predicted_" + g.key, g.predicted);
    add("gap_" + g.key, g.achieved - g.predicted);
  }
  return m;
}

std::string format_seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f s", s);
  return text;
}

void say(std::FILE* progress, const std::string& text) {
  if (progress) std::fprintf(progress, "deploy: %s\n", text.c_str());
}

// Wall-clock UTC with microseconds: when the valves started to move (tag "loop_started_at").
std::string utc_now_us() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count() % 1000000;
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char text[48];
  std::snprintf(text, sizeof text, "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(us));
  return text;
}

rig::DeploySummary summary_of(const Context& x, const sim::Scenario& s) {
  rig::DeploySummary d;
  d.scenario = s.name;
  d.rig_name = x.plan.rig.name;
  d.backend = x.plan.rig.backend;
  d.controller_kind = controller::kind_name(x.controller.config.kind);
  d.controller_source = x.controller.source;
  d.tuning_run_id = x.controller.run_id;
  d.plant_source = x.model.source;
  d.pace = x.request.rig.pace;
  d.dry_run = x.request.rig.dry_run;
  return d;
}

db::NewRun new_run(const Context& x, const rig::DeploySummary& d, const sim::Scenario& s) {
  db::NewRun nr;
  nr.kind = db::RunKind::deployment;
  // The name says where the controller came from, so that a tuned and a built-in controller of
  // one kind stay apart in listings and comparisons.
  const std::string origin = !d.tuning_run_id.empty()                   ? " tuned in " + d.tuning_run_id
                             : d.controller_source == d.controller_kind ? " built-in"
                                                                        : " from " + d.controller_source;
  nr.name = std::string(d.dry_run ? "dry-run " : "deploy ") + d.controller_kind + origin + " " + s.name + " on " +
            x.plan.rig.name;
  nr.config_json = run_config_json(x, s);
  if (x.plan.rig.backend == "sim") nr.seed = static_cast<std::int64_t>(x.plan.rig.sim.seed);
  return nr;
}

rig::DeploySummary deploy_one(const Context& x, std::size_t index) {
  const sim::Scenario& s = x.plan.scenarios[index];
  rig::DeploySummary d = summary_of(x, s);
  const rig::RigConfig& rig = x.plan.rig;
  auto backend = rig::make_backend(rig.backend, rig, s.payload_kg, s.f0_n);
  backend->configure();  // a missing card is refused here, before a run exists
  const db::NewRun nr = new_run(x, d, s);
  RunScope scope(x.store, nr);
  d.run_id = scope.id();
  scope.guard([&] {
    if (!d.tuning_run_id.empty()) add_parents(x.store, d.run_id, {{d.tuning_run_id, LineageRole::controller}});
    x.store.add_artifact(
        d.run_id, {artifact::kController, artifact::kToml, controller::controller_config_to_toml(x.controller.config)});
    if (rig.source.front() != '(')
      x.store.add_artifact(d.run_id, {artifact::kRig, artifact::kToml, read_file(rig.source)});
    auto writer = x.store.open_sample_writer(d.run_id, rig::sample_columns(backend->measures_supply()));
    say(x.progress, d.run_id + ": " + nr.name + " (" + rig::pace_name(d.pace) + ", " +
                        format_seconds(s.duration_s + rig.ramp_in_s + rig.ramp_out_s) + ")");
    rig::run_scenario(x.request.rig, x.plan, index, *backend, *writer, x.progress, &d,
                      [&] { x.store.set_tag(d.run_id, "loop_started_at", utc_now_us()); });
    x.store.add_metrics(d.run_id, run_metrics(d));
    x.store.add_artifact(d.run_id, {artifact::kTiming, artifact::kJson, d.loop.timing.to_json()});
  });
  d.status = d.end == rig::DeployEnd::finished ? db::RunStatus::finished : db::RunStatus::aborted;
  scope.finish(d.status, d.failure);
  return d;
}

}  // namespace

std::vector<rig::DeploySummary> deploy(const DeployRequest& request, db::Store& store, std::FILE* progress) {
  std::string why;
  if (!request.IsValid(&why)) throw InputError(why);
  DeployRequest q = request;
  const ControllerSource controller = resolve_controller(q.controller, &store, "--controller");
  q.rig.controller = controller.config;
  const PlantSource model = model_of_controller(controller, store);
  const rig::DeployPlan plan = rig::plan_deployment(q.rig, select_scenarios(q), model.params, model.source);
  const Context x{q, controller, model, plan, store, progress};
  db::install_stop_handlers();
  std::vector<rig::DeploySummary> out;
  for (std::size_t i = 0; i < plan.scenarios.size(); ++i) {
    out.push_back(deploy_one(x, i));
    say(progress, out.back().BriefReport());
    if (db::stop_requested()) break;  // a signal ends the deployment, not just this scenario
  }
  return out;
}

}  // namespace pneuforce::workflow
