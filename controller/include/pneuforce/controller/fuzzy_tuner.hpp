#pragma once
// One gain tuner of the SMFC (docs/controller.md, "Fuzzy gain tuning"): normalize the input,
// z = min(|input|/input_scale, 1), run the four-set identity-rule Mamdani system on [0, 1] and
// denormalize, gain = gain_min + Y*(gain_max - gain_min). Built once from its configuration;
// gain() allocates nothing.
#include <cmath>

#include "pneuforce/controller/mamdani.hpp"
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

class FuzzyGainTuner {
 public:
  FuzzyGainTuner() = default;
  // Throws InputError when the configuration is invalid (the message names the key).
  explicit FuzzyGainTuner(const FuzzySystemConfig& config);

  double normalized_input(double input) const {
    const double z = std::fabs(input) * inverse_scale_;
    return z < 1.0 ? z : 1.0;  // NaN stays NaN: the engine maps it to the midpoint
  }
  // Y in [0, 1], the centroid of the normalized system.
  double normalized_output(double input) const { return engine_.evaluate(normalized_input(input)); }
  double gain(double input) const { return gain_min_ + normalized_output(input) * gain_span_; }
  // The gain on the input the configuration names: the paper's signal or the reference's rate.
  double scheduled_gain(double paper_input, double reference_rate_nps) const {
    return gain(config_.input == TunerInput::reference_rate ? reference_rate_nps : paper_input);
  }

  const fuzzy::MamdaniSiso& engine() const { return engine_; }
  const FuzzySystemConfig& config() const { return config_; }

 private:
  FuzzySystemConfig config_;
  fuzzy::MamdaniSiso engine_;
  double inverse_scale_ = 1.0, gain_min_ = 0.0, gain_span_ = 1.0;
};

// The identity rule base of Tables 1-2 (Zero -> Zero, ..., Large -> Large) on the four sets.
fuzzy::MamdaniSiso make_four_set_system(const FuzzySystemConfig& config);

}  // namespace pneuforce::controller
