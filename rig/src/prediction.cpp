#include "prediction.hpp"

#include <cstdio>

#include "pneuforce/sim/episode.hpp"

namespace pneuforce::rig::detail {

namespace {
std::string over(const char* what, double value, const char* unit, double t, const char* key, double limit,
                 const std::string& source) {
  char text[256];
  std::snprintf(text, sizeof text, "the model (%s) predicts %s = %.4g %s at t = %.3f s, beyond limits.%s = %.4g %s",
                source.c_str(), what, value, unit, t, key, limit, unit);
  return text;
}
}  // namespace

Prediction predict(const PlantSource& plant, const controller::Controller& prototype, const sim::Scenario& scenario,
                   const Limits& limits) {
  auto c = prototype.clone();
  sim::EpisodeOptions options;
  options.record = true;  // the limits are checked on the predicted trajectory
  const sim::EpisodeResult r = sim::run_closed_loop(plant.params, *c, scenario, options);
  Prediction p;
  p.metrics = r.metrics;
  if (!r.ok) {
    p.problem = "the model (" + plant.source + ") predicts a failed run: " + r.failure;
    return p;
  }
  const sim::Trace& tr = r.trace;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    if (tr.f_true[k] > limits.force_max_n)
      p.problem = over("f", tr.f_true[k], "N", tr.t[k], "force_max_n", limits.force_max_n, plant.source);
    else if (tr.f_true[k] < limits.force_min_n)
      p.problem = over("f", tr.f_true[k], "N", tr.t[k], "force_min_n", limits.force_min_n, plant.source);
    else if (tr.p1_true[k] > limits.p1_max_pa)
      p.problem = over("p1", tr.p1_true[k], "Pa", tr.t[k], "p1_max_pa", limits.p1_max_pa, plant.source);
    else if (tr.p2_true[k] > limits.p2_max_pa)
      p.problem = over("p2", tr.p2_true[k], "Pa", tr.t[k], "p2_max_pa", limits.p2_max_pa, plant.source);
    if (!p.problem.empty()) break;
  }
  return p;
}

}  // namespace pneuforce::rig::detail
