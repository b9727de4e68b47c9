#pragma once
// Where a plant or a controller comes from: a built-in name, a TOML file, or a run of the
// database. One resolver each, used by every command that takes a plant or a controller, and
// the contracts between stages: the plant of a run, its uncertainty, the controller of a run.
#include <optional>
#include <string>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/robust.hpp"

namespace pneuforce::workflow {

enum class SourceKind { builtin, file, run };
const char* to_string(SourceKind kind);

struct PlantSource {
  plant::Params params;
  SourceKind kind = SourceKind::builtin;
  std::string source;    // "simulated-rig", "file.toml" or "run r7k2m9"
  std::string run_id;    // the run it came from ("" unless kind == run)
  std::string artifact;  // the run's artifact it was read from ("" for its parameter records)
};

struct ControllerSource {
  controller::ControllerConfig config;
  SourceKind kind = SourceKind::builtin;
  std::string source;  // "pi", "file.toml" or "run r7k2m9"
  std::string run_id;  // the tuning run it came from ("" unless kind == run)
};

// Built-in plants: "reference" (the spec's reference rig) and "simulated-rig".
std::optional<plant::Params> builtin_plant(const std::string& name);

// The plant a run holds: its plant artifact (artifact::kPlant or a legacy name) over the
// reference rig, else its parameter records over the reference rig; nullopt when it has
// neither. A parameter record that names no plant parameter, or a plant that is not valid, is
// an InputError naming the run.
std::optional<PlantSource> plant_of_run(db::Store& store, const std::string& run_id);

// The parameter covariance of an identification run: its identification artifact's covariance
// (or its correlation scaled by the parameters' standard errors), else independent errors from
// the parameter records; empty when the run has neither.
tune::PlantUncertainty uncertainty_of_run(db::Store& store, const std::string& run_id);

// The controller a run holds (artifact::kController); nullopt when it has none.
std::optional<ControllerSource> controller_of_run(db::Store& store, const std::string& run_id);

// "NAME | FILE.toml | RUN_ID": a built-in, a file (an existing file or a name ending in .toml),
// else a run of `store` (nullptr: no database, the argument must be a built-in or a file).
// `option` prefixes the messages ("--plant"). Unknown arguments are an InputError.
PlantSource resolve_plant(const std::string& argument, db::Store* store, const std::string& option);
ControllerSource resolve_controller(const std::string& argument, db::Store* store, const std::string& option);

// The model that predicts a deployed controller: the plant of the tuning run it came from, else
// of that run's plant parent (the identification), else the simulated rig's nominal parameters.
PlantSource model_of_controller(const ControllerSource& controller, db::Store& store);

}  // namespace pneuforce::workflow
