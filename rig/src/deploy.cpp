#include "pneuforce/rig/deploy.hpp"

#include <cmath>
#include <functional>

#include "deploy_sources.hpp"
#include "prediction.hpp"
#include "pneuforce/controller/factory.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/rig/realtime.hpp"
#include "pneuforce/rig/supervisor.hpp"

namespace pneuforce::rig {

bool DeployOptions::IsValid(std::string* error) const {
  if (rig == RigBackendKind::comedi && rig_config.empty()) {
    if (error) *error = "--rig comedi: needs --rig-config FILE.toml (the card's channel map and calibration)";
    return false;
  }
  return true;
}

const char* to_string(RigBackendKind kind) { return kind == RigBackendKind::comedi ? "comedi" : "sim"; }

std::optional<RigBackendKind> parse_rig_backend(std::string_view text) {
  if (text == "sim") return RigBackendKind::sim;
  if (text == "comedi") return RigBackendKind::comedi;
  return std::nullopt;
}

const char* to_string(DeployEnd end) {
  switch (end) {
    case DeployEnd::finished:
      return "finished";
    case DeployEnd::tripped:
      return "tripped";
    case DeployEnd::interrupted:
      return "interrupted";
  }
  return "?";
}

std::optional<DeployEnd> parse_deploy_end(std::string_view text) {
  for (const DeployEnd e : {DeployEnd::finished, DeployEnd::tripped, DeployEnd::interrupted})
    if (text == to_string(e)) return e;
  return std::nullopt;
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

std::vector<GapItem> sim_to_real_gap(const sim::Metrics& predicted, const sim::Metrics& achieved) {
  std::vector<GapItem> gap;
  const auto p = predicted.items();
  const auto a = achieved.items();
  for (std::size_t i = 0; i < p.size(); ++i) gap.push_back({p[i].first, p[i].second, a[i].second});
  return gap;
}

DeployEnd end_of(const LoopResult& loop) {
  if (!loop.aborted) return DeployEnd::finished;
  return loop.trip.trip == Trip::sigint || loop.trip.trip == Trip::sigterm ? DeployEnd::interrupted
                                                                           : DeployEnd::tripped;
}

}  // namespace

DeployPlan plan_deployment(const DeployOptions& o, std::vector<sim::Scenario> scenarios, const plant::Params& model,
                           const std::string& model_source) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  DeployPlan plan{rig_for(o), controller::make_controller(o.controller), std::move(scenarios), {}};
  for (const auto& s : plan.scenarios) {
    const std::string problem = envelope_problem(plan.rig, plan.prototype->period_s(), s);
    if (!problem.empty()) throw InputError("deploy: refused before the valves move: " + problem);
  }
  if (o.dry_run) return plan;
  const detail::PlantSource plant{model, model_source};
  for (const auto& s : plan.scenarios) {
    const detail::Prediction p = detail::predict(plant, *plan.prototype, s, plan.rig.limits);
    if (!p.problem.empty() && !o.skip_prediction_check)
      throw InputError("deploy: refused before the valves move: scenario '" + s.name + "': " + p.problem +
                       " (--no-prediction-check to try it on the rig anyway)");
    plan.predicted.push_back(p.metrics);
  }
  return plan;
}

void run_scenario(const DeployOptions& o, const DeployPlan& plan, std::size_t index, Backend& backend,
                  db::SampleWriter& writer, std::FILE* progress, DeploySummary* d,
                  const std::function<void()>& loop_started) {
  const RigConfig& rig = plan.rig;
  const sim::Scenario& s = plan.scenarios.at(index);
  Supervisor supervisor(rig.limits, rig.period_s, backend.measures_supply());
  LoopOptions lo;
  lo.period_s = rig.period_s;
  lo.pace = o.pace;
  lo.ramp_in_s = rig.ramp_in_s;
  lo.ramp_out_s = rig.ramp_out_s;
  lo.dry_run = o.dry_run;
  lo.safe = rig.safe;
  auto c = plan.prototype->clone();
  if (loop_started) loop_started();
  {
    RealtimeScope rt(rig.rt_priority, o.realtime_scheduling && o.pace == Pace::realtime);
    d->memory_locked = rt.memory_locked();
    d->fifo = rt.fifo();
    d->warnings = rt.warnings();
    for (const auto& w : d->warnings)  // warnings are not progress: --quiet keeps them
      std::fprintf(progress ? progress : stderr, "deploy: warning: %s\n", w.c_str());
    d->loop = run_loop({backend, c.get(), supervisor, &writer, &db::stop_signal}, s, lo);
  }
  writer.flush();
  d->samples_committed = writer.rows_committed();
  d->samples_dropped = writer.rows_dropped();
  if (!o.dry_run && !d->loop.aborted && index < plan.predicted.size())
    d->gap = sim_to_real_gap(plan.predicted[index], d->loop.metrics);
  d->end = end_of(d->loop);
  d->failure = d->loop.reason;
}

}  // namespace pneuforce::rig
