#include "pneuforce/workflow/sources.hpp"

#include <algorithm>
#include <filesystem>

#include "pneuforce/controller/factory.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/identification.hpp"
#include "pneuforce/workflow/lineage.hpp"

namespace pneuforce::workflow {

const char* to_string(SourceKind kind) {
  switch (kind) {
    case SourceKind::builtin:
      return "builtin";
    case SourceKind::file:
      return "file";
    case SourceKind::run:
      return "run";
  }
  return "?";
}

std::optional<plant::Params> builtin_plant(const std::string& name) {
  if (name == "reference") return plant::reference_params();
  if (name == "simulated-rig") return plant::simulated_rig_params();
  return std::nullopt;
}

namespace {

bool names_a_file(const std::string& argument) {
  std::error_code ec;
  return std::filesystem::is_regular_file(argument, ec) || argument.ends_with(".toml");
}

std::optional<db::ArtifactRecord> plant_artifact(db::Store& store, const std::string& run_id, std::string* name) {
  if (auto a = store.artifact(run_id, artifact::kPlant)) return *name = artifact::kPlant, a;
  for (const char* legacy : artifact::kLegacyPlant)
    if (auto a = store.artifact(run_id, legacy)) return *name = legacy, a;
  return std::nullopt;
}

}  // namespace

std::optional<PlantSource> plant_of_run(db::Store& store, const std::string& run_id) {
  PlantSource p{plant::reference_params(), SourceKind::run, "run " + run_id, run_id, ""};
  std::string name;
  if (const auto a = plant_artifact(store, run_id, &name)) {
    p.artifact = name;
    p.params = plant::params_from_toml_string(a->content, "run " + run_id + " " + name, plant::reference_params());
    return p;
  }
  const auto records = store.parameters(run_id);
  if (records.empty()) return std::nullopt;
  for (const auto& r : records) {
    const auto id = plant::find_param(r.name);
    if (!id) throw InputError("run " + run_id + ": parameter '" + r.name + "' is not a plant parameter");
    p.params[*id] = r.value;
  }
  std::string why;
  if (!plant::is_valid(p.params, &why)) throw InputError("run " + run_id + ": " + why);
  return p;
}

tune::PlantUncertainty uncertainty_of_run(db::Store& store, const std::string& run_id) {
  std::vector<plant::ParamId> ids;
  std::vector<double> std_errors;
  for (const auto& p : store.parameters(run_id))
    if (!p.fixed && p.std_error && *p.std_error > 0.0)
      if (auto id = plant::find_param(p.name)) ids.push_back(*id), std_errors.push_back(*p.std_error);
  const tune::PlantUncertainty independent = tune::PlantUncertainty::from_std_errors(ids, std_errors);
  std::optional<IdentificationRecord> record;
  try {
    record = load_identification(store, run_id);
  } catch (const InputError&) {
    return independent;  // an unreadable record leaves the parameters' own errors
  }
  if (!record || record->covariance_names.empty()) return independent;
  tune::PlantUncertainty full;
  for (const auto& n : record->covariance_names)
    if (auto id = plant::find_param(n)) full.ids.push_back(*id);
  if (full.ids.size() != record->covariance_names.size()) return independent;
  full.covariance = record->covariance;
  if (record->covariance_is_correlation) {
    // Scaled by the standard errors; a parameter without one leaves the independent errors.
    for (Eigen::Index i = 0; i < full.covariance.rows(); ++i) {
      const auto it = std::find(ids.begin(), ids.end(), full.ids[static_cast<std::size_t>(i)]);
      if (it == ids.end()) return independent;
      const double s = std_errors[static_cast<std::size_t>(it - ids.begin())];
      full.covariance.row(i) *= s;
      full.covariance.col(i) *= s;
    }
  }
  return full.IsValid(nullptr) ? full : independent;
}

std::optional<ControllerSource> controller_of_run(db::Store& store, const std::string& run_id) {
  const auto a = store.artifact(run_id, artifact::kController);
  if (!a) return std::nullopt;
  return ControllerSource{
      controller::parse_controller_config(a->content, "run " + run_id + " " + artifact::kController), SourceKind::run,
      "run " + run_id, run_id};
}

PlantSource resolve_plant(const std::string& argument, db::Store* store, const std::string& option) {
  if (auto p = builtin_plant(argument)) return {*p, SourceKind::builtin, argument, "", ""};
  if (names_a_file(argument))
    return {plant::load_params_toml(argument, plant::reference_params()), SourceKind::file, argument, "", ""};
  if (!store)
    throw InputError(option + ": unknown plant '" + argument +
                     "' (expected reference, simulated-rig or a parameter TOML file)");
  const auto run = store->find_run(argument);
  if (!run)
    throw InputError(option + ": '" + argument + "' is neither a parameter TOML file nor a run id in " + store->path());
  try {
    if (auto p = plant_of_run(*store, run->id)) return *p;
  } catch (const InputError& e) {
    throw InputError(option + ": " + e.what());
  }
  throw InputError(option + ": run " + run->id + " has no " + artifact::kPlant + " artifact and no parameters");
}

ControllerSource resolve_controller(const std::string& argument, db::Store* store, const std::string& option) {
  if (controller::is_builtin_controller(argument))
    return {controller::builtin_controller_config(argument), SourceKind::builtin, argument, ""};
  if (names_a_file(argument)) return {controller::load_controller_config(argument), SourceKind::file, argument, ""};
  if (!store)
    throw InputError("unknown controller '" + argument + "' (expected pi, smc, smfc or a controller TOML file)");
  const auto run = store->find_run(argument);
  if (!run)
    throw InputError(option + ": '" + argument +
                     "' is not pi, smc, smfc, a controller TOML file or a run id in the database");
  if (auto c = controller_of_run(*store, run->id)) return *c;
  throw InputError(option + ": run " + run->id + " (" + db::to_string(run->kind) + ") has no '" +
                   artifact::kController + "' artifact");
}

PlantSource model_of_controller(const ControllerSource& controller, db::Store& store) {
  auto named = [](PlantSource p) {
    p.source += p.artifact.empty() ? " parameters" : " " + p.artifact;
    return p;
  };
  if (!controller.run_id.empty()) {
    // A tuning's own parameter records are the controller's, not a plant: only its artifact.
    if (store.artifact(controller.run_id, artifact::kPlant))
      if (auto p = plant_of_run(store, controller.run_id)) return named(*p);
    for (const auto& parent : parents_in_role(store, controller.run_id, LineageRole::plant))
      if (auto p = plant_of_run(store, parent)) return named(*p);
  }
  return {plant::simulated_rig_params(), SourceKind::builtin, "the simulated rig's nominal parameters", "", ""};
}

}  // namespace pneuforce::workflow
