#pragma once
// Short scenarios and the nominal plant, so that tuning tests run in seconds.
#include <utility>
#include <vector>

#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/scenario.hpp"
#include "pneuforce/tune/objective.hpp"

namespace pneuforce::tune::testing {

// The reference cycloid, a sine-high and a payload case, each cut to its first second or two.
inline ObjectiveOptions short_objective() {
  ObjectiveOptions o;
  o.scenarios.clear();
  for (auto [name, duration] :
       {std::pair{"cycloid", 2.0}, std::pair{"sine-high", 1.0}, std::pair{"sine-low-p3", 1.5}}) {
    sim::Scenario s = *sim::find_scenario(name);
    s.duration_s = duration;
    o.scenarios.push_back(s);
  }
  return o;
}

inline std::vector<PlantVariant> nominal_plant() {
  return {PlantVariant{"nominal", plant::simulated_rig_params(), 0.0}};
}

}  // namespace pneuforce::tune::testing
