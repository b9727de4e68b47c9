// pneuforce tune's options from the command line's choices (workflow/tune.hpp).
#include <tuple>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/scenario.hpp"
#include "pneuforce/tune/config.hpp"
#include "pneuforce/tune/presets.hpp"
#include "pneuforce/workflow/tune.hpp"

namespace pneuforce::workflow {

tune::TuneOptions tune_options(const TuneChoices& o) {
  tune::TuneOptions t;
  // The preset's start and coordinates; its equivalent control is rebuilt on the plant tuned on.
  const tune::TunePreset preset =
      tune::make_preset(*tune::parse_preset(o.controller), plant::simulated_rig_params(), !o.no_equivalent);
  t.start = o.start.empty() ? preset.start : controller::load_controller_config(o.start);
  t.parameters = preset.parameters;
  // One yardstick for every controller (docs/tuning.md, "One yardstick"): each case's cost against
  // the hand-set SMFC with equivalent control on the plant tuned on, so that tunings of different
  // controllers minimise the same function. A configuration file may set its own.
  t.objective.reference = tune::make_preset(tune::Preset::smfc, plant::simulated_rig_params(), true).start;
  t.yardstick = tune::Yardstick::reference;
  t.validation = tune::default_validation_scenarios();  // candidates chosen on it (docs/tuning.md, "Validation")
  t.restarts = kRestarts;
  t.pareto_stage = kParetoStage;
  if (!o.start.empty() && o.controller_given && t.start.kind != preset.start.kind)
    throw InputError("--start: " + o.start + " is a " + controller::kind_name(t.start.kind) + " controller, not " +
                     o.controller);
  if (!o.config.empty()) t = tune::load_tune_options(o.config, t);
  auto scenarios = [](const std::vector<std::string>& names, const char* option) {
    try {
      auto list = sim::scenarios_by_name(names);
      if (list.empty()) throw InputError("expected at least one scenario");
      return list;
    } catch (const InputError& e) {
      throw InputError(std::string(option) + ": " + e.what());
    }
  };
  if (!o.scenarios.empty()) t.objective.scenarios = scenarios(o.scenarios, "--scenarios");
  // --validation / --holdout: a list replaces the set, "none" empties it, nothing keeps it.
  for (auto [names, set, option] :
       {std::tuple{&o.validation, &t.validation, "--validation"}, std::tuple{&o.holdout, &t.holdout, "--holdout"}}) {
    if (*names == std::vector<std::string>{"none"})
      set->clear();
    else if (!names->empty())
      *set = scenarios(*names, option);
  }
  for (const auto& w : o.warm_starts) t.warm_starts.push_back(controller::load_controller_config(w));
  if (!o.yardstick.empty()) t.yardstick = *tune::parse_yardstick(o.yardstick);
  if (o.budget >= 0) t.budget = o.budget;
  if (o.restarts >= 0) t.restarts = o.restarts;
  if (o.no_pareto_stage) t.pareto_stage = false;
  if (o.robust >= 0) t.robust.variants = o.robust;
  if (o.time_limit_s >= 0.0) t.time_limit_s = o.time_limit_s;
  if (o.seed_given) t.seed = t.objective.seed = t.robust.seed = o.seed;
  if (o.noise && o.ideal) throw InputError("--noise and --ideal: choose one");
  if (o.noise) t.objective.rig = tune::RigMode::noisy;
  if (o.ideal) t.objective.rig = tune::RigMode::ideal;
  // Checked once the rig is known, so that the refusal names the flag (ObjectiveOptions would name its key).
  if (o.noise_draws >= 0) {
    if (t.objective.rig != tune::RigMode::noisy)
      throw InputError("--noise-draws: needs --noise (or rig = \"noisy\" in the configuration file)");
    t.objective.noise_draws = o.noise_draws;
  }
  if (!o.global.empty()) t.global_algorithm = o.global;
  if (!o.local.empty()) t.local_algorithm = o.local;
  std::string why;
  if (!t.IsValid(&why)) throw InputError("tune: " + why);
  return t;
}

}  // namespace pneuforce::workflow
