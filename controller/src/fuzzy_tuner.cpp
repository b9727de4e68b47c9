#include "pneuforce/controller/fuzzy_tuner.hpp"

#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {

fuzzy::MamdaniSiso make_four_set_system(const FuzzySystemConfig& config) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("fuzzy system: " + why);
  const auto in = fuzzy::four_set_partition(config.in_b1, config.in_b2);
  const auto out = fuzzy::four_set_partition(config.out_b1, config.out_b2);
  const fuzzy::Rule rules[4] = {{0, 0}, {1, 1}, {2, 2}, {3, 3}};
  fuzzy::MamdaniSiso system;
  if (!system.configure(in, out, rules, {0.0, 1.0}, {0.0, 1.0}, &why)) throw InputError("fuzzy system: " + why);
  return system;
}

FuzzyGainTuner::FuzzyGainTuner(const FuzzySystemConfig& config)
    : config_(config),
      engine_(make_four_set_system(config)),
      inverse_scale_(1.0 / config.input_scale),
      gain_min_(config.gain_min),
      gain_span_(config.gain_max - config.gain_min) {}

}  // namespace pneuforce::controller
