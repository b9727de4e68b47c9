#include <cmath>
#include <string>

#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {

using plant::ParamId;

const char* to_string(Stage stage) {
  switch (stage) {
    case Stage::mechanics:
      return "mechanics";
    case Stage::valves:
      return "valves";
    case Stage::joint:
      return "joint";
  }
  return "?";
}
const char* to_string(Termination t) {
  switch (t) {
    case Termination::converged:
      return "converged";
    case Termination::iteration_cap:
      return "iteration cap";
    case Termination::failed:
      return "failed";
  }
  return "?";
}
const char* to_string(Simulation s) {
  switch (s) {
    case Simulation::plant:
      return "plant";
    case Simulation::mechanics:
      return "mechanics";
    case Simulation::valves:
      return "valves";
  }
  return "?";
}
const char* to_string(Scale scale) { return scale == Scale::log ? "log" : "linear"; }
const char* to_string(Loss loss) {
  switch (loss) {
    case Loss::none:
      return "none";
    case Loss::huber:
      return "huber";
    case Loss::cauchy:
      return "cauchy";
  }
  return "?";
}

std::array<ParameterConfig, plant::kParamCount> IdentifyOptions::default_parameters() {
  // The simulated rig's valve (deadband 0.02, lag 3 ms) is the reference rig family's valve: the
  // model starts from it, fixed, because a model without it biases the conductances.
  const plant::Params start = plant::simulated_rig_params();
  std::array<ParameterConfig, plant::kParamCount> out{};
  for (const auto& row : plant::param_table()) {
    ParameterConfig& c = out[static_cast<int>(row.id)];
    c.free = row.identified_by_default;
    c.start = start[row.id];
    c.lower = row.lower;
    c.upper = row.upper;
    c.scale = Scale::linear;
  }
  for (ParamId id : {ParamId::c_fill1, ParamId::c_exh1, ParamId::c_fill2, ParamId::c_exh2, ParamId::stiffness_npm,
                     ParamId::mass_kg, ParamId::stribeck_mps})
    out[static_cast<int>(id)].scale = Scale::log;
  // The contact point lies inside the stroke; the table's range is the physical one.
  out[static_cast<int>(ParamId::contact_m)].upper = start[ParamId::stroke_m];
  return out;
}

plant::Params IdentifyOptions::start_params() const {
  plant::Params p;
  for (int i = 0; i < plant::kParamCount; ++i) p.values[i] = parameters[i].start;
  return p;
}

int IdentifyOptions::free_count() const {
  int n = 0;
  for (const auto& c : parameters) n += c.free ? 1 : 0;
  return n;
}

bool IdentifyOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  for (const auto& row : plant::param_table()) {
    const ParameterConfig& c = parameters[static_cast<int>(row.id)];
    const std::string key = "parameters." + std::string(row.name);
    if (!(std::isfinite(c.start) && std::isfinite(c.lower) && std::isfinite(c.upper)))
      return refuse(key + ": start and bounds must be finite");
    if (!c.free) continue;
    if (row.id == ParamId::payload_kg || row.id == ParamId::friction_smoothing_mps)
      return refuse(key + ": cannot be free (the payload is known per experiment; the smoothing is numerical)");
    if (!(c.lower < c.upper)) return refuse(key + ": lower must be below upper");
    if (c.start < c.lower || c.start > c.upper) return refuse(key + ": start outside [lower, upper]");
    if (c.scale == Scale::log && !(c.lower > 0.0)) return refuse(key + ": log scale needs lower > 0");
  }
  std::string why;
  if (!plant::is_valid(start_params(), &why)) return refuse("start values: " + why);
  if (free_count() == 0) return refuse("parameters: no parameter is free");
  if (free_count() > kMaxFreeParameters)
    return refuse("parameters: at most " + std::to_string(kMaxFreeParameters) + " can be free at once, " +
                  std::to_string(free_count()) + " are");
  if (stages.empty()) return refuse("solver.stages: at least one stage");
  if (max_iterations < 1) return refuse("solver.max_iterations: must be >= 1");
  if (!(function_tolerance > 0.0)) return refuse("solver.function_tolerance: must be > 0");
  if (!(stop_fraction_of_std_error >= 0.0 && stop_fraction_of_std_error < 1.0))
    return refuse("solver.stop_fraction_of_std_error: must be in [0, 1) (0: off)");
  if (coarse_segment_stride < 1 || coarse_segment_stride > 64)
    return refuse("solver.coarse_segment_stride: must be in [1, 64] (1: off)");
  if (!(segment_s > 0.0)) return refuse("solver.segment_s: must be > 0");
  if (diagnostic_lags < 1 || diagnostic_lags > 1000) return refuse("diagnostic_lags: must be in [1, 1000]");
  if (!(diagnostic_decimation_s > 0.0 && diagnostic_decimation_s <= 1.0))
    return refuse("diagnostic_decimation_s: must be in (0, 1] s");
  if (!(continuity_weight >= 0.0)) return refuse("solver.continuity_weight: must be >= 0");
  if (!(loss_scale > 0.0)) return refuse("solver.loss_scale: must be > 0");
  if (!(integrator_tolerance_scale > 0.0 && integrator_tolerance_scale <= 1000.0))
    return refuse("solver.integrator_tolerance_scale: must be in (0, 1000]");
  if (!(integrator_fixed_step_s >= 0.0 && integrator_fixed_step_s <= 1e-2))
    return refuse("solver.integrator_fixed_step_s: must be in [0, 0.01] s (0: adaptive)");
  if (num_threads < 1) return refuse("solver.num_threads: must be >= 1");
  if (!(min_reciprocal_condition_number > 0.0 && min_reciprocal_condition_number < 1.0))
    return refuse("solver.min_reciprocal_condition_number: must be in (0, 1)");
  if (!(geometry_tolerance > 0.0)) return refuse("solver.geometry_tolerance: must be > 0");
  return true;
}

}  // namespace pneuforce::identify
