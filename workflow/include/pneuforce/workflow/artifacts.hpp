#pragma once
// The names of the artifacts the stages hand each other through the run database, in one
// place. A stage writes under these names and reads under them; the legacy names are what
// older databases hold, read but never written.
#include <array>

namespace pneuforce::workflow::artifact {

// The plant parameters (plant/params.hpp TOML): an identification's result, the plant a tuning
// or a simulation ran on.
inline constexpr const char* kPlant = "plant.toml";
// Written by identifications before the artifact names were fixed here.
inline constexpr std::array<const char*, 1> kLegacyPlant = {"params.toml"};
// A controller configuration (controller/config.hpp TOML): a tuning's result, the controller a
// deployment or a simulation ran.
inline constexpr const char* kController = "controller.toml";
inline constexpr const char* kStartController = "controller-start.toml";  // where a tuning started
// The identification result (identification.hpp): parameters, covariance, fits, traces.
inline constexpr const char* kIdentification = "identification.json";
inline constexpr const char* kIdentifyConfig = "identify-config.toml";
inline constexpr const char* kCeresSummary = "ceres-summary.txt";
inline constexpr const char* kTuneHistory = "history.json";
inline constexpr const char* kTuneSummary = "tune-summary.txt";
inline constexpr const char* kRig = "rig.toml";        // the rig configuration a deployment used
inline constexpr const char* kTiming = "timing.json";  // a deployment's loop timing

inline constexpr const char* kToml = "application/toml";
inline constexpr const char* kJson = "application/json";
inline constexpr const char* kText = "text/plain";

}  // namespace pneuforce::workflow::artifact
