#include "deploy_sources.hpp"

#include <filesystem>

#include "pneuforce/controller/factory.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::rig::detail {

ControllerSource resolve_controller(const std::string& argument, db::Store& store) {
  ControllerSource c;
  if (controller::is_builtin_controller(argument)) {
    c.config = controller::builtin_controller_config(argument);
    c.source = argument;
    return c;
  }
  std::error_code ec;
  if (std::filesystem::is_regular_file(argument, ec) || argument.ends_with(".toml")) {
    c.config = controller::load_controller_config(argument);
    c.source = argument;
    return c;
  }
  const auto run = store.find_run(argument);
  if (!run)
    throw InputError("--controller: '" + argument + "' is not pi, smc, smfc, a controller TOML file or a run id in the database");
  const auto artifact = store.artifact(run->id, "controller.toml");
  if (!artifact)
    throw InputError("--controller: run " + run->id + " (" + db::to_string(run->kind) + ") has no 'controller.toml' artifact");
  c.config = controller::parse_controller_config(artifact->content, "run " + run->id + " controller.toml");
  c.source = "run " + run->id;
  c.tuning_run_id = run->id;
  return c;
}

namespace {
std::optional<PlantSource> plant_of_run(db::Store& store, const std::string& run_id) {
  const auto artifact = store.artifact(run_id, "plant.toml");
  if (!artifact) return std::nullopt;
  const std::string source = "run " + run_id + " plant.toml";
  return PlantSource{plant::params_from_toml_string(artifact->content, source, plant::reference_params()), source};
}
}  // namespace

PlantSource resolve_plant(const ControllerSource& controller, db::Store& store) {
  if (!controller.tuning_run_id.empty()) {
    if (auto p = plant_of_run(store, controller.tuning_run_id)) return *p;
    for (const auto& parent : store.parents(controller.tuning_run_id))
      if (auto p = plant_of_run(store, parent.parent_id)) return *p;
  }
  return PlantSource{plant::simulated_rig_params(), "the simulated rig's nominal parameters"};
}

std::vector<sim::Scenario> select_scenarios(const DeployOptions& o) {
  std::vector<sim::Scenario> out;
  if (!o.reference_csv.empty()) {
    sim::Scenario s = sim::scenario_from_csv(o.reference_csv, 0.0, 0.0);
    s.f0_n = std::max(0.0, s.at(0.0).f);  // the simulated rig starts where the reference does
    out.push_back(s);
  }
  for (const auto& name : o.scenarios) {
    if (name == "all") {
      for (auto& s : sim::reference_scenarios()) out.push_back(s);
      continue;
    }
    auto s = sim::find_scenario(name);
    if (!s)
      throw InputError("--scenario: unknown scenario '" + name +
                       "' (expected all, cycloid, sine-low, sine-high, multisine, sine-<F>hz, optionally with -p<kg>)");
    out.push_back(*s);
  }
  for (auto& s : out)
    if (o.payload_kg >= 0.0) s.payload_kg = o.payload_kg;
  return out;
}

}  // namespace pneuforce::rig::detail
