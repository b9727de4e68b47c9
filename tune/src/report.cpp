// TuneSummary's reports, in the manner of ceres::Solver::Summary: one line, or the whole story.
#include <algorithm>
#include <cstdio>
#include <string>

#include "pneuforce/tune/tune.hpp"

namespace pneuforce::tune {

namespace {
std::string format(const char* fmt, auto... args) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, fmt, args...);
  return buffer;
}

void episode_table(std::string& out, const char* title, const std::vector<EpisodeScore>& episodes) {
  if (episodes.empty()) return;
  out += format("\n%s (nominal plant)\n", title);
  out += format("  %-16s %9s %9s %9s %9s %9s %9s  %s\n", "scenario", "cost", "iae_ns", "rmse_n", "max_abs_n",
                "tv_per_s", "air_g", "status");
  for (const auto& e : episodes)
    out += format("  %-16s %9.4f %9.3f %9.3f %9.2f %9.3f %9.3f  %s\n", e.scenario.c_str(), e.cost, e.metrics.iae_ns,
                  e.metrics.rmse_n, e.metrics.max_abs_n, e.metrics.tv_per_s, e.metrics.air_g,
                  e.ok ? "ok" : e.failure.c_str());
}
}  // namespace

std::string TuneSummary::BriefReport() const {
  std::string out = format("tune %s: cost %.6g -> %.6g (%.1f %% lower) in %lld evaluations, %.1f s, %d parameters, %s",
                           controller_kind.c_str(), start_cost, best_cost, improvement_pct(), evaluations, time_s,
                           dimension, to_string(status));
  if (!tuned_holdout.empty())
    out += format("; held out %.6g -> %.6g (%.1f %% lower, gap %.1f points)", start_holdout_cost, holdout_cost,
                  holdout_improvement_pct(), generalisation_gap_pct());
  if (candidates > 0) out += "; chosen on validation: " + chosen;
  if (restart_costs.size() > 1) out += format("; restart %d of %zu kept", restart_chosen + 1, restart_costs.size());
  if (pareto_evaluations > 0)
    out += format("; Pareto stage %lld evaluations, regret %.6g against the search's result", pareto_evaluations,
                  pareto_cost);
  if (status == Termination::failed) out += ": " + message;
  return out;
}

std::string TuneSummary::FullReport() const {
  std::string out = "Tuning report\n=============\n";
  out += format("controller        %s (%d tuned coordinates)\n", controller_kind.c_str(), dimension);
  out += format("start terms       %s\ntuned terms       %s\n", start_terms.c_str(), tuned_terms.c_str());
  out += format(
      "objective         %s error, %s normalisation, %d scenarios x %d plants, %s over cases "
      "(ratios to %s), %s over plants\n",
      error_metric.c_str(), normalisation.c_str(), scenarios, variants, case_aggregate.c_str(), yardstick.c_str(),
      aggregate.c_str());
  out += format("threads           %d\n", threads);
  out += format("evaluations       %lld\n", evaluations);
  out += format("time              %.2f s\n", time_s);
  out += format("termination       %s%s%s\n", to_string(status), message.empty() ? "" : ": ", message.c_str());
  out += format("start cost        %.6g\nbest cost         %.6g (%.1f %% lower)\n", start_cost, best_cost,
                improvement_pct());
  if (candidates > 0)
    out += format(
        "validation        basin refined: %s; %d candidates; chosen: %s (cost %.6g over in-sample + "
        "validation cases; the best in sample cost %.6g)\n",
        basin.c_str(), candidates, chosen.c_str(), validation_cost, best_in_sample_cost);
  if (restart_costs.size() > 1) {
    out += format("restarts          %zu; kept restart-%d; costs on in-sample + validation cases (noise of restart-1):",
                  restart_costs.size(), restart_chosen + 1);
    for (double c : restart_costs) out += format(" %.6g", c);
    out += "\n";
  }
  if (pareto_evaluations > 0)
    out +=
        format("Pareto stage      %lld evaluations; regret %.6g against the search's result (below 1: cases lowered)\n",
               pareto_evaluations, pareto_cost);
  if (!tuned_holdout.empty())
    out += format("held-out cost     %.6g -> %.6g (%.1f %% lower; generalisation gap %.1f points)\n",
                  start_holdout_cost, holdout_cost, holdout_improvement_pct(), generalisation_gap_pct());
  out += "\nStages\n";
  for (const auto& st : stages)
    out += format("  %-12s %-14s %3d coordinates %6lld evaluations %8.2f s  own best %-10.6g best %.6g  %s (%s)\n",
                  st.stage.c_str(), st.algorithm.c_str(), st.dimension, st.evaluations, st.time_s, st.stage_cost,
                  st.best_cost, to_string(st.status), st.result.c_str());
  out += "\nParameters\n";
  int width = 28;  // the longest name sets the column (equivalent.damping_washout_hz is 29)
  for (const auto& p : parameters) width = std::max(width, static_cast<int>(p.coordinate.name.size()));
  out += format("  %-*s %-9s %-20s %12s %12s %12s %12s\n", width, "name", "unit", "scale", "lower", "upper", "start",
                "tuned");
  for (const auto& p : parameters) {
    const bool bounded = p.coordinate.scale == CoordinateScale::linear || p.coordinate.scale == CoordinateScale::log ||
                         p.coordinate.scale == CoordinateScale::fraction;
    out += format("  %-*s %-9s %-20s %12s %12s %12.6g %12.6g\n", width, p.coordinate.name.c_str(),
                  p.coordinate.unit.c_str(), to_string(p.coordinate.scale),
                  bounded ? format("%.4g", p.coordinate.lower).c_str() : "min_gap",
                  bounded ? format("%.4g", p.coordinate.upper).c_str() : "min_gap", p.start, p.tuned);
  }
  episode_table(out, "Start controller, in sample", start_episodes);
  episode_table(out, "Tuned controller, in sample", tuned_episodes);
  episode_table(out, "Start controller, held out", start_holdout);
  episode_table(out, "Tuned controller, held out", tuned_holdout);
  return out;
}

}  // namespace pneuforce::tune
