#include "pneuforce/rig/deploy.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "deploy_sources.hpp"
#include "prediction.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/rig/realtime.hpp"

namespace pneuforce::rig {

bool DeployOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (controller.empty()) return refuse("--controller: required (RUN_ID, FILE.toml, pi, smc or smfc)");
  if (rig != "sim" && rig != "comedi") return refuse("--rig: expected sim or comedi, got '" + rig + "'");
  if (rig == "comedi" && rig_config.empty())
    return refuse("--rig comedi: needs --rig-config FILE.toml (the card's channel map and calibration)");
  if (scenarios.empty() == reference_csv.empty())
    return refuse("deploy: give --scenario NAME... or --reference FILE.csv (exactly one of them)");
  if (!std::isfinite(payload_kg) || payload_kg > 50.0) return refuse("--payload: expected a mass in [0, 50] kg");
  return true;
}

std::string envelope_problem(const RigConfig& rig, double controller_period_s, const sim::Scenario& s) {
  char text[320];
  if (std::abs(controller_period_s - rig.period_s) > 1e-9 * rig.period_s) {
    std::snprintf(text, sizeof text, "the controller's period %g s is not the rig's %g s (%s)", controller_period_s,
                  rig.period_s, rig.source.c_str());
    return text;
  }
  const Limits& l = rig.limits;
  const double lo = l.force_min_n + l.reference_margin_n, hi = l.force_max_n - l.reference_margin_n;
  const long long periods = std::llround(s.duration_s / rig.period_s);
  for (long long k = 0; k <= periods; ++k) {
    const double t = static_cast<double>(k) * rig.period_s;
    const double f = s.at(t).f;
    if (!(f >= lo && f <= hi)) {
      std::snprintf(text, sizeof text,
                    "scenario '%s' asks for %.1f N at t = %.3f s, outside the rig's force envelope [%.1f, %.1f] N "
                    "(limits.force_min_n/force_max_n less reference_margin_n, %s)",
                    s.name.c_str(), f, t, lo, hi, rig.source.c_str());
      return text;
    }
  }
  if (!(s.payload_kg >= 0.0)) return "scenario '" + s.name + "': payload must be >= 0 kg";
  return "";
}

namespace {

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string run_config_json(const DeployOptions& o, const RigConfig& rig, const detail::ControllerSource& c,
                            const sim::Scenario& s) {
  nlohmann::json j = {{"command", "deploy"},
                      {"controller", c.source},
                      {"controller_kind", controller::kind_name(c.config.kind)},
                      {"rig", rig.name},
                      {"backend", rig.backend},
                      {"rig_config", rig.source},
                      {"scenario", s.name},
                      {"duration_s", s.duration_s},
                      {"payload_kg", s.payload_kg},
                      {"pace", pace_name(o.pace)},
                      {"dry_run", o.dry_run},
                      {"period_s", rig.period_s},
                      {"ramp_in_s", rig.ramp_in_s},
                      {"ramp_out_s", rig.ramp_out_s},
                      {"safe", {rig.safe.u1, rig.safe.u2}},
                      {"limits",
                       {{"force_min_n", rig.limits.force_min_n}, {"force_max_n", rig.limits.force_max_n},
                        {"p1_max_pa", rig.limits.p1_max_pa}, {"p2_max_pa", rig.limits.p2_max_pa},
                        {"command_rate_per_s", rig.limits.command_rate_per_s},
                        {"frozen_periods", rig.limits.frozen_periods},
                        {"max_consecutive_overruns", rig.limits.max_consecutive_overruns}}}};
  if (!o.reference_csv.empty()) j["reference_csv"] = o.reference_csv;
  return j.dump();
}

std::vector<db::MetricRecord> run_metrics(const DeploySummary& d) {
  std::vector<db::MetricRecord> m;
  auto add = [&](const std::string& key, double value) { m.push_back({d.scenario, key, value}); };
  const LoopTiming& t = d.loop.timing;
  add("periods", static_cast<double>(t.periods));
  add("missed_periods", static_cast<double>(t.missed_periods));
  add("overruns", static_cast<double>(t.overruns));
  add("longest_overrun_run", static_cast<double>(t.longest_overrun_run));
  const std::pair<const char*, const TimingStats*> stats[] = {{"latency", &t.wake_latency}, {"compute", &t.compute}};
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
  for (const GapItem& g : d.gap) {
    add("predicted_" + g.key, g.predicted);
    add("gap_" + g.key, g.achieved - g.predicted);
  }
  return m;
}

std::vector<GapItem> sim_to_real_gap(const sim::Metrics& predicted, const sim::Metrics& achieved) {
  std::vector<GapItem> gap;
  const auto p = predicted.items();
  const auto a = achieved.items();
  for (std::size_t i = 0; i < p.size(); ++i) gap.push_back({p[i].first, p[i].second, a[i].second});
  return gap;
}

struct Context {
  const DeployOptions& options;
  const RigConfig& rig;
  const detail::ControllerSource& controller;
  const controller::Controller& prototype;
  const detail::PlantSource& plant;
  db::Store& store;
  std::FILE* progress;
};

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

void run_and_record(const Context& x, const sim::Scenario& s, Backend& backend, db::SampleWriter& writer, DeploySummary* d) {
  Supervisor supervisor(x.rig.limits, x.rig.period_s, backend.measures_supply());
  LoopOptions lo;
  lo.period_s = x.rig.period_s;
  lo.pace = x.options.pace;
  lo.ramp_in_s = x.rig.ramp_in_s;
  lo.ramp_out_s = x.rig.ramp_out_s;
  lo.dry_run = x.options.dry_run;
  lo.safe = x.rig.safe;
  auto c = x.prototype.clone();
  x.store.set_tag(d->run_id, "loop_started_at", utc_now_us());
  {
    RealtimeScope rt(x.rig.rt_priority, x.options.realtime_scheduling && x.options.pace == Pace::realtime);
    d->memory_locked = rt.memory_locked();
    d->fifo = rt.fifo();
    d->warnings = rt.warnings();
    for (const auto& w : d->warnings)  // warnings are not progress: --quiet keeps them
      std::fprintf(x.progress ? x.progress : stderr, "deploy: warning: %s\n", w.c_str());
    d->loop = run_loop({backend, c.get(), supervisor, &writer, &db::stop_signal}, s, lo);
  }
  writer.flush();
  d->samples_committed = writer.rows_committed();
  d->samples_dropped = writer.rows_dropped();
}

DeploySummary deploy_one(const Context& x, const sim::Scenario& s, const detail::Prediction& prediction) {
  DeploySummary d;
  d.scenario = s.name;
  d.rig_name = x.rig.name;
  d.backend = x.rig.backend;
  d.controller_kind = controller::kind_name(x.controller.config.kind);
  d.controller_source = x.controller.source;
  d.tuning_run_id = x.controller.tuning_run_id;
  d.plant_source = x.plant.source;
  d.pace = x.options.pace;
  d.dry_run = x.options.dry_run;

  auto backend = make_backend(x.rig.backend, x.rig, s.payload_kg, s.f0_n);
  backend->configure();  // a missing card is refused here, before a run exists

  db::NewRun nr;
  nr.kind = db::RunKind::deployment;
  // The name says where the controller came from, so that a tuned and a built-in controller of
  // one kind stay apart in listings and comparisons.
  const std::string origin = !d.tuning_run_id.empty() ? " tuned in " + d.tuning_run_id
                             : d.controller_source == d.controller_kind ? " built-in" : " from " + d.controller_source;
  nr.name = std::string(x.options.dry_run ? "dry-run " : "deploy ") + d.controller_kind + origin + " " + s.name + " on " + x.rig.name;
  nr.config_json = run_config_json(x.options, x.rig, x.controller, s);
  if (x.rig.backend == "sim") nr.seed = static_cast<std::int64_t>(x.rig.sim.seed);
  d.run_id = x.store.create_run(nr);
  try {
    if (!d.tuning_run_id.empty()) x.store.add_lineage(d.run_id, {{d.tuning_run_id, "controller"}});
    x.store.add_artifact(d.run_id, {"controller.toml", "application/toml", controller::controller_config_to_toml(x.controller.config)});
    if (x.rig.source.front() != '(') x.store.add_artifact(d.run_id, {"rig.toml", "application/toml", file_text(x.rig.source)});
    auto writer = x.store.open_sample_writer(d.run_id, sample_columns(backend->measures_supply()));
    say(x.progress, d.run_id + ": " + nr.name + " (" + pace_name(x.options.pace) + ", " +
                        format_seconds(s.duration_s + x.rig.ramp_in_s + x.rig.ramp_out_s) + ")");
    run_and_record(x, s, *backend, *writer, &d);
    if (!x.options.dry_run && !d.loop.aborted) d.gap = sim_to_real_gap(prediction.metrics, d.loop.metrics);
    x.store.add_metrics(d.run_id, run_metrics(d));
    x.store.add_artifact(d.run_id, {"timing.json", "application/json", d.loop.timing.to_json()});
    d.status = d.loop.aborted ? db::RunStatus::aborted : db::RunStatus::finished;
    d.reason = d.loop.reason;
    x.store.finish_run(d.run_id, d.status, d.reason);
  } catch (const std::exception& e) {
    x.store.finish_run(d.run_id, db::RunStatus::failed, e.what());
    throw;
  }
  return d;
}

RigConfig rig_for(const DeployOptions& o) {
  RigConfig rig = o.rig_config.empty() ? default_sim_rig_config() : load_rig_config(o.rig_config);
  if (o.rig == "comedi" && !rig.comedi.f.present)
    throw InputError(rig.source + ": no [comedi] table: --rig comedi needs the card's channel map and calibration");
  rig.backend = o.rig;
  return rig;
}
}  // namespace

std::vector<DeploySummary> deploy(const DeployOptions& o, db::Store& store, std::FILE* progress) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const RigConfig rig = rig_for(o);
  const detail::ControllerSource controller = detail::resolve_controller(o.controller, store);
  const auto prototype = controller::make_controller(controller.config);
  const auto scenarios = detail::select_scenarios(o);
  for (const auto& s : scenarios) {
    const std::string problem = envelope_problem(rig, prototype->period_s(), s);
    if (!problem.empty()) throw InputError("deploy: refused before the valves move: " + problem);
  }
  const detail::PlantSource plant = detail::resolve_plant(controller, store);
  std::vector<detail::Prediction> predictions(scenarios.size());
  if (!o.dry_run) {
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      predictions[i] = detail::predict(plant, *prototype, scenarios[i], rig.limits);
      if (!predictions[i].problem.empty() && !o.skip_prediction_check)
        throw InputError("deploy: refused before the valves move: scenario '" + scenarios[i].name + "': " +
                         predictions[i].problem + " (--no-prediction-check to try it on the rig anyway)");
    }
  }
  const Context x{o, rig, controller, *prototype, plant, store, progress};
  db::install_stop_handlers();
  std::vector<DeploySummary> out;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    out.push_back(deploy_one(x, scenarios[i], predictions[i]));
    say(progress, out.back().BriefReport());
    if (db::stop_requested()) break;  // a signal ends the deployment, not just this scenario
  }
  return out;
}

}  // namespace pneuforce::rig
