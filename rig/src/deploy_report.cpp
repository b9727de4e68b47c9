// The deployment summary as one line, a full report and JSON (Ceres-style summaries).
#include <cstdio>

#include <nlohmann/json.hpp>

#include "pneuforce/rig/deploy.hpp"

namespace pneuforce::rig {

namespace {
std::string format(const char* fmt, auto... args) {
  char text[512];
  std::snprintf(text, sizeof text, fmt, args...);
  return text;
}

std::string timing_row(const char* name, const TimingStats& s) {
  if (s.count() == 0) return format("  %-14s %10s\n", name, "(not paced)");
  return format("  %-14s %10.1f %10.1f %10.1f %10.1f\n", name, s.min_s() * 1e6, s.mean_s() * 1e6,
                s.percentile_s(0.99) * 1e6, s.max_s() * 1e6);
}

nlohmann::json stats_json(const TimingStats& s) {
  return {{"count", s.count()},
          {"min_us", s.min_s() * 1e6},
          {"mean_us", s.mean_s() * 1e6},
          {"p99_us", s.percentile_s(0.99) * 1e6},
          {"max_us", s.max_s() * 1e6}};
}
}  // namespace

std::string DeploySummary::BriefReport() const {
  std::string line = format("%s %s %s on %s (%s%s): %s", run_id.c_str(), scenario.c_str(), controller_kind.c_str(),
                            rig_name.c_str(), pace_name(pace), dry_run ? ", dry run" : "", db::to_string(status));
  if (!failure.empty()) line += " (" + failure + ")";
  if (!dry_run && !loop.aborted) {
    line += format(", rmse %.3g N", loop.metrics.rmse_n);
    for (const GapItem& g : gap)
      if (g.key == "rmse_n") line += format(" (predicted %.3g N)", g.predicted);
  }
  const LoopTiming& t = loop.timing;
  line += format(", %lld periods", t.periods);
  if (t.wake_latency.count()) line += format(", latency p99 %.0f us", t.wake_latency.percentile_s(0.99) * 1e6);
  line += format(", compute p99 %.0f us, %lld overruns", t.compute.percentile_s(0.99) * 1e6, t.overruns);
  if (samples_dropped) line += format(", %llu samples DROPPED", static_cast<unsigned long long>(samples_dropped));
  return line;
}

std::string DeploySummary::FullReport() const {
  std::string r = format("Deployment %s: %s (%s) on rig %s [%s], scenario %s, pace %s%s\n", run_id.c_str(),
                         controller_kind.c_str(), controller_source.c_str(), rig_name.c_str(), backend.c_str(),
                         scenario.c_str(), pace_name(pace), dry_run ? ", dry run (valves held safe)" : "");
  r += format("Status: %s%s%s\n", db::to_string(status), failure.empty() ? "" : ": ", failure.c_str());
  r += format("Real time: SCHED_FIFO %s, memory locked %s\n", fifo ? "yes" : "no", memory_locked ? "yes" : "no");
  for (const auto& w : warnings) r += "  warning: " + w + "\n";
  const LoopTiming& t = loop.timing;
  r += format("Timing (us)      %10s %10s %10s %10s\n", "min", "mean", "p99", "max");
  r += timing_row("wake latency", t.wake_latency);
  r += timing_row("compute", t.compute);
  r += format("Periods %lld, missed %lld, overruns %lld, longest run of overruns %lld\n", t.periods, t.missed_periods,
              t.overruns, t.longest_overrun_run);
  r += format("Samples: %llu committed, %llu dropped\n", static_cast<unsigned long long>(samples_committed),
              static_cast<unsigned long long>(samples_dropped));
  if (dry_run) return r;
  if (gap.empty()) {
    r += "Metrics (scenario phase):\n";
    for (const auto& [key, value] : loop.metrics.items()) r += format("  %-10s %12.5g\n", key.c_str(), value);
    return r;
  }
  r += format("Sim-to-real gap (model: %s)\n", plant_source.c_str());
  r += format("  %-10s %12s %12s %12s\n", "metric", "predicted", "achieved", "gap");
  for (const GapItem& g : gap)
    r += format("  %-10s %12.5g %12.5g %+12.4g\n", g.key.c_str(), g.predicted, g.achieved, g.achieved - g.predicted);
  return r;
}

std::string DeploySummary::to_json() const {
  nlohmann::json metrics = nlohmann::json::object(), predicted = nlohmann::json::object();
  if (!dry_run)
    for (const auto& [key, value] : loop.metrics.items()) metrics[key] = value;
  for (const GapItem& g : gap) predicted[g.key] = g.predicted;
  const LoopTiming& t = loop.timing;
  nlohmann::json j = {{"run_id", run_id},
                      {"scenario", scenario},
                      {"rig", rig_name},
                      {"backend", backend},
                      {"controller", controller_kind},
                      {"controller_source", controller_source},
                      {"tuning_run", tuning_run_id},
                      {"pace", pace_name(pace)},
                      {"dry_run", dry_run},
                      {"status", db::to_string(status)},
                      {"reason", failure},
                      {"end", to_string(end)},
                      {"metrics", metrics},
                      {"predicted", predicted},
                      {"model", plant_source},
                      {"timing",
                       {{"periods", t.periods},
                        {"missed_periods", t.missed_periods},
                        {"overruns", t.overruns},
                        {"longest_overrun_run", t.longest_overrun_run},
                        {"wake_latency", stats_json(t.wake_latency)},
                        {"compute", stats_json(t.compute)}}},
                      {"sched_fifo", fifo},
                      {"memory_locked", memory_locked},
                      {"warnings", warnings},
                      {"samples_committed", samples_committed},
                      {"samples_dropped", samples_dropped}};
  return j.dump();
}

}  // namespace pneuforce::rig
