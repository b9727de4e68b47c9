#pragma once
// What the model predicts for a controller on a scenario, before the valves move: the metrics
// for the sim-to-real gap, and whether the predicted run stays inside the rig's limits. A
// controller the model already sees tripping the rig is refused, not tried.
#include <string>

#include "deploy_sources.hpp"
#include "pneuforce/controller/controller.hpp"
#include "pneuforce/rig/rig_config.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::rig::detail {

struct Prediction {
  sim::Metrics metrics;
  std::string problem;  // "" when the predicted run is finite and inside the limits
};

Prediction predict(const PlantSource& plant, const controller::Controller& prototype, const sim::Scenario& scenario,
                   const Limits& limits);

}  // namespace pneuforce::rig::detail
