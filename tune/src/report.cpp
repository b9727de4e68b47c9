// TuneSummary's reports, in the manner of ceres::Solver::Summary: one line, or the whole story.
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
  return format("tune %s: cost %.6g -> %.6g (%.1f %% lower) in %lld evaluations, %.1f s, %d parameters, %s",
                controller_kind.c_str(), start_cost, best_cost, improvement_pct(), evaluations, time_s, dimension,
                termination.c_str());
}

std::string TuneSummary::FullReport() const {
  std::string out = "Tuning report\n=============\n";
  out += format("controller        %s (%d tuned coordinates)\n", controller_kind.c_str(), dimension);
  out += format("objective         %s error, %s normalisation, %d scenarios x %d plants, %s over plants\n",
                error_metric.c_str(), normalisation.c_str(), scenarios, variants, aggregate.c_str());
  out += format("threads           %d\n", threads);
  out += format("evaluations       %lld\n", evaluations);
  out += format("time              %.2f s\n", time_s);
  out += format("termination       %s%s%s\n", termination.c_str(), message.empty() ? "" : ": ", message.c_str());
  out += format("start cost        %.6g\nbest cost         %.6g (%.1f %% lower)\n", start_cost, best_cost, improvement_pct());
  out += "\nStages\n";
  for (const auto& st : stages)
    out += format("  %-7s %-14s %7lld evaluations %8.2f s  best %.6g  (%s)\n", st.stage.c_str(), st.algorithm.c_str(),
                  st.evaluations, st.time_s, st.best_cost, st.result.c_str());
  out += "\nParameters\n";
  out += format("  %-28s %-9s %-20s %12s %12s %12s %12s\n", "name", "unit", "scale", "lower", "upper", "start", "tuned");
  for (const auto& p : parameters) {
    const bool bounded = p.coordinate.scale == CoordinateScale::linear || p.coordinate.scale == CoordinateScale::log ||
                         p.coordinate.scale == CoordinateScale::fraction;
    out += format("  %-28s %-9s %-20s %12s %12s %12.6g %12.6g\n", p.coordinate.name.c_str(), p.coordinate.unit.c_str(),
                  to_string(p.coordinate.scale), bounded ? format("%.4g", p.coordinate.lower).c_str() : "min_gap",
                  bounded ? format("%.4g", p.coordinate.upper).c_str() : "min_gap", p.start, p.tuned);
  }
  episode_table(out, "Start controller", start_episodes);
  episode_table(out, "Tuned controller", tuned_episodes);
  return out;
}

}  // namespace pneuforce::tune
