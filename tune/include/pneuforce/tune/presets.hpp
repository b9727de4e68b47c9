#pragma once
// The controllers a comparison tunes, with the same terms and the same objective
// (docs/tuning.md, "Presets"), the embedding of a tuned baseline into another kind (warm starts)
// and a one-line description of the terms a controller has, for every table.
#include <optional>
#include <string>
#include <string_view>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/parameterisation.hpp"

namespace pneuforce::tune {

enum class Preset {
  pi,                // PI (kp, ki)
  smc,               // the fixed-gain SMC of eq. 9 (c1, alpha1, alpha2, lambda, eps)
  model_based_smc,   // equivalent control plus pure switching: alpha = 0, lambda*sat(s/eps), c1
  smfc,              // the sliding mode fuzzy controller (29 coordinates with shared valves)
  smfc_fixed_gains,  // ablation: the SMFC with gain_min = gain_max (no fuzzy adaptation)
};
const char* to_string(Preset preset);  // "pi", "smc", "model-based-smc", "smfc", "smfc-fixed-gains"
std::optional<Preset> parse_preset(std::string_view name);

struct TunePreset {
  Preset preset = Preset::smfc;
  controller::ControllerConfig start;
  ParameterSelection parameters;
};

// The preset's start (the hand-set defaults of its kind) and what is tuned. With `equivalent`
// the start carries the equivalent control built on `plant` (gain 1, no extra preview, full
// friction and deadband shares), and its four coordinates are tuned; the model-based SMC always
// has it.
TunePreset make_preset(Preset preset, const plant::Params& plant, bool equivalent);

// `from` as a controller of `into`'s kind, for a warm start (the fields `from` does not
// determine come from `into`):
//   SMC  -> SMFC  gain_min = gain_max = the SMC's gain in every system: exactly the SMC;
//   PI   -> SMFC  alpha1 = ki, alpha2 = kp, c1 = ki/kp, lambda = 0, fixed, beta = +alpha
//                 (ratio 1: no switching): exactly the PI;
//   PI   -> SMC   the same gains and beta: exactly the PI;
//   same kind     unchanged.
// The equivalent control, filter and period come from `from`. nullopt for anything else.
// `smfc` (an SMFC without a rate schedule) with `schedule`'s scale and filter and a schedule
// that holds its eps and damping_per_s at rest and in motion: the same controller, to the bit.
controller::ControllerConfig with_constant_rate_schedule(controller::ControllerConfig smfc,
                                                         const controller::RateScheduleConfig& schedule);

std::optional<controller::ControllerConfig> embed_controller(const controller::ControllerConfig& from,
                                                             const controller::ControllerConfig& into);

// Which terms a controller has, e.g. "SMC (alpha, lambda*sat(s/eps)) + equivalent control
// (gain 1, preview 0 ms, friction 1, deadband 1)" or "SMFC, fixed gains".
std::string controller_terms(const controller::ControllerConfig& config);

}  // namespace pneuforce::tune
