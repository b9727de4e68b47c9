#pragma once
// Where a deployment's pieces come from: the controller (a built-in, a TOML file or a tuning
// run's "controller.toml"), the model that predicts it (the tuning's "plant.toml", else an
// identification parent's, else the simulated rig's nominal parameters) and the scenarios.
#include <string>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/rig/deploy.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::rig::detail {

struct ControllerSource {
  controller::ControllerConfig config;
  std::string source;         // "pi", "file.toml" or "run r7k2m9"
  std::string tuning_run_id;  // "" unless it came from a run
};

struct PlantSource {
  plant::Params params;
  std::string source;
};

ControllerSource resolve_controller(const std::string& argument, db::Store& store);
PlantSource resolve_plant(const ControllerSource& controller, db::Store& store);
std::vector<sim::Scenario> select_scenarios(const DeployOptions& options);

}  // namespace pneuforce::rig::detail
