#pragma once
// The reference scenarios of ../shared/spec/scenarios.md (cycloid, sine-low, sine-high, each
// with payload 0 or 3 kg, "-p3"), references read from CSV (t,f_ref), and the other shapes the
// workbench uses for validation (sine at any frequency, multisine, steps).
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/controller/controller.hpp"

namespace pneuforce::sim {

enum class ReferenceShape { cycloid, sine, multisine, table, smooth_steps };

struct SineComponent {
  double amplitude_n, frequency_hz, phase_rad;
};

struct Scenario {
  std::string name;
  ReferenceShape shape = ReferenceShape::sine;
  double duration_s = 10.0;
  double f0_n = 50.0;
  double payload_kg = 0.0;
  // cycloid: from low_n to high_n over rise_s, then held.
  double low_n = 20.0, high_n = 220.0, rise_s = 2.0;
  // sine: mean - amplitude*cos(2 pi f t); multisine: mean + sum of components.
  double mean_n = 150.0, amplitude_n = 100.0, frequency_hz = 0.5;
  std::vector<SineComponent> components;
  // table: linear interpolation between (t, f_ref) points, held beyond the ends.
  std::vector<double> table_t, table_f;
  // smooth_steps: step_levels_n[0] until hold_s, then every hold_s a move to the next level
  // over transition_s along the septic smoothstep 35u^4 - 84u^5 + 70u^6 - 20u^7 (u in [0, 1]),
  // whose first three derivatives vanish at both ends: force rate, its rate and the jerk are
  // continuous, as a feedforward that uses them needs. The last level is held.
  std::vector<double> step_levels_n;
  double hold_s = 1.0, transition_s = 0.3;

  // The reference and its first three derivatives at time t (table: slope only).
  controller::Reference at(double t) const;
};

// The six reference cases in the spec's order: cycloid, sine-low, sine-high, then the -p3 ones.
std::vector<Scenario> reference_scenarios();
// A named scenario: the six above, plus "sine-<f>hz" (any frequency, 150 -/+ 100 N, 10 periods
// or 5 s), "multisine" and "smooth-steps" (validation shapes not in the tuning set: steps
// 50 -> 150 -> 90 -> 210 -> 120 -> 60 N every second, 0.3 s transitions, 6 s); "-p<kg>" sets the payload
// (e.g. "sine-low-p1.5"). nullopt for an unknown name.
std::optional<Scenario> find_scenario(const std::string& name);
std::vector<std::string> scenario_names();

// A reference from a CSV file with columns t,f_ref (header row required, any order, other
// columns ignored); bad rows are refused with file, line and column (InputError).
Scenario scenario_from_csv(const std::string& path, double f0_n, double payload_kg);

}  // namespace pneuforce::sim

namespace pneuforce::sim {

// The scenario list every command and configuration takes: each entry is "all" (the six
// reference cases), a name find_scenario knows, or several of them separated by commas
// ("cycloid,sine-low-p3"). An unknown name is an InputError "unknown scenario 'x' (expected all,
// cycloid, ...)" for the caller to prefix with its option or key. An empty list gives none.
std::vector<Scenario> scenarios_by_name(const std::vector<std::string>& names);

}  // namespace pneuforce::sim
