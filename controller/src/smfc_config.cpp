// Validation and the documented defaults of the SMC and SMFC configurations. Every message is
// "key: reason" with the key relative to the struct (the TOML loader turns it into
// FILE:LINE:COL: key 'smfc.valve1.alpha1.in_b1': reason).
#include <cmath>
#include <string>

#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

namespace {

bool refuse(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

bool finite(double v) { return std::isfinite(v); }

// Prefixes a nested struct's message with the key of its table.
bool nested(bool ok, const std::string& prefix, std::string* error) {
  if (!ok && error) *error = prefix + "." + *error;
  return ok;
}

bool valid_breakpoints(double b1, double b2, const char* k1, const char* k2, std::string* error) {
  if (!finite(b1) || !(b1 > 0.0 && b1 < 1.0)) return refuse(error, std::string(k1) + ": must lie in (0, 1)");
  if (!finite(b2) || !(b2 > 0.0 && b2 < 1.0)) return refuse(error, std::string(k2) + ": must lie in (0, 1)");
  if (!(b1 < b2))
    return refuse(error, std::string(k2) + ": must be greater than " + k1 + " (0 < " + k1 + " < " + k2 + " < 1)");
  // The engine divides by each set's edge widths (b1, b2 - b1, 1 - b2): one below ~5.6e-309
  // has no finite inverse and gave memberships of inf (found by fuzz_fuzzy_export).
  if (!finite(1.0 / b1) || !finite(1.0 / (b2 - b1)) || !finite(1.0 / (1.0 - b2)))
    return refuse(error, std::string(k2) + ": breakpoints too close to each other or to 0 or 1");
  return true;
}

bool positive(double v, const char* key, std::string* error) {
  if (finite(v) && v > 0.0) return true;
  return refuse(error, std::string(key) + ": must be a finite number > 0");
}

bool valid_period(double period_s, std::string* error) {
  if (is_valid_period_s(period_s)) return true;
  return refuse(error, std::string("period_s: ") + kPeriodExpectation);
}

bool non_negative(double v, const char* key, std::string* error) {
  if (finite(v) && v >= 0.0) return true;
  return refuse(error, std::string(key) + ": must be a finite number >= 0");
}

}  // namespace

const char* tuner_input_name(TunerInput input) {
  return input == TunerInput::reference_rate ? "reference_rate" : "paper";
}

std::optional<TunerInput> parse_tuner_input(std::string_view name) {
  if (name == "paper") return TunerInput::paper;
  if (name == "reference_rate") return TunerInput::reference_rate;
  return std::nullopt;
}

bool FuzzySystemConfig::IsValid(std::string* error) const {
  if (!positive(input_scale, "input_scale", error)) return false;
  // The tuner multiplies by 1/input_scale: below ~5.6e-309 (a denormal) that is infinite and
  // every input would normalise to NaN or 1 (found by fuzz_fuzzy_export).
  if (!std::isfinite(1.0 / input_scale)) return refuse(error, "input_scale: too small to invert");
  if (!valid_breakpoints(in_b1, in_b2, "in_b1", "in_b2", error)) return false;
  if (!valid_breakpoints(out_b1, out_b2, "out_b1", "out_b2", error)) return false;
  if (!non_negative(gain_min, "gain_min", error)) return false;
  if (!finite(gain_max)) return refuse(error, "gain_max: must be a finite number");
  if (gain_min > gain_max) return refuse(error, "gain_max: must be >= gain_min");
  return true;
}

bool BetaConfig::IsValid(std::string* error) const {
  if (mode == BetaMode::ratio) {
    for (auto [v, key] : {std::pair{ratio1, "ratio1"}, std::pair{ratio2, "ratio2"}})
      if (!(finite(v) && v >= -1.0 && v <= 1.0))
        return refuse(error, std::string(key) + ": must lie in [-1, 1] (-1: beta = -alpha)");
    return true;
  }
  for (auto [v, key] : {std::pair{value1, "value1"}, std::pair{value2, "value2"}})
    if (!(finite(v) && v <= 0.0))
      return refuse(error, std::string(key) +
                               ": must be a finite number <= 0 (beta <= 0 <= alpha is the reaching condition's sign)");
  return true;
}

bool ValveTunerConfig::IsValid(std::string* error) const {
  return nested(alpha1.IsValid(error), "alpha1", error) && nested(alpha2.IsValid(error), "alpha2", error) &&
         nested(lambda.IsValid(error), "lambda", error) && nested(beta.IsValid(error), "beta", error);
}

bool FrictionCompensationConfig::IsValid(std::string* error) const {
  if (!non_negative(coulomb_n, "coulomb_n", error) || !non_negative(static_n, "static_n", error) ||
      !positive(stribeck_mps, "stribeck_mps", error) || !positive(smoothing_mps, "smoothing_mps", error) ||
      !non_negative(viscous_nspm, "viscous_nspm", error) || !positive(stiffness_npm, "stiffness_npm", error) ||
      !positive(force_rate_per_command_nps, "force_rate_per_command_nps", error) ||
      !non_negative(gain, "gain", error) || !positive(velocity_filter_hz, "velocity_filter_hz", error))
    return false;
  return true;
}

bool SmcConfig::IsValid(std::string* error) const {
  if (!non_negative(c1, "c1", error) || !non_negative(alpha1, "alpha1", error) ||
      !non_negative(alpha2, "alpha2", error) || !non_negative(lambda, "lambda", error) ||
      !non_negative(eps, "eps", error))
    return false;
  if (!nested(beta.IsValid(error), "beta", error)) return false;
  if (!positive(filter_hz, "filter_hz", error) || !valid_period(period_s, error)) return false;
  return nested(friction.IsValid(error), "friction", error) && nested(equivalent.IsValid(error), "equivalent", error);
}

bool RateScheduleConfig::IsValid(std::string* error) const {
  if (!(finite(scale_nps) && scale_nps >= 1.0e-3 && scale_nps <= 1.0e6))
    return refuse(error, "scale_nps: must lie in [0.001, 1e6] N/s");
  if (!(finite(filter_s) && filter_s > 0.0 && filter_s <= 10.0))
    return refuse(error, "filter_s: must lie in (0, 10] s");
  if (!non_negative(eps_at_rest, "eps_at_rest", error) || !non_negative(eps_in_motion, "eps_in_motion", error))
    return false;
  for (auto [v, key] : {std::pair{damping_at_rest_per_s, "damping_at_rest_per_s"},
                        std::pair{damping_in_motion_per_s, "damping_in_motion_per_s"}})
    if (!(finite(v) && v >= 0.0 && v <= kMaxDampingPerS))
      return refuse(error, std::string(key) + ": must lie in [0, 1000] 1/s");
  return true;
}

bool SmfcConfig::IsValid(std::string* error) const {
  if (!nested(c1.IsValid(error), "c1", error)) return false;
  const int valves = share_valve_tuners ? 1 : 2;
  for (int i = 0; i < valves; ++i)
    if (!nested(valve[i].IsValid(error), "valve" + std::to_string(i + 1), error)) return false;
  if (!non_negative(eps, "eps", error)) return false;
  if (!positive(filter_hz, "filter_hz", error) || !valid_period(period_s, error)) return false;
  return nested(friction.IsValid(error), "friction", error) && nested(equivalent.IsValid(error), "equivalent", error) &&
         nested(rate_schedule.IsValid(error), "rate_schedule", error);
}

}  // namespace pneuforce::controller
