#pragma once
// One episode on the simulated rig: a controller in closed loop on a scenario, or commands
// replayed in open loop. The trace holds what a rig log holds (measured channels, commands,
// reference), the true states and the controller internals. With record = false nothing is
// kept but the metrics, and an episode allocates nothing once its objects exist (tuning).
#include <string>
#include <vector>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::sim {

struct Trace {
  std::vector<double> t, u1, u2, p1, p2, x, f, f_ref;
  std::vector<double> x_true, v_true, p1_true, p2_true, f_true;
  std::vector<double> f_filt, df, idf, s, c1;
  std::vector<double> alpha1_1, alpha2_1, lambda_1, alpha1_2, alpha2_2, lambda_2;
  void reserve(std::size_t n);
  std::size_t size() const { return t.size(); }
};

struct EpisodeOptions {
  plant::SimulatedRigOptions rig{};
  bool record = true;
  // An episode stops early (and fails) when the state goes non-finite or the piston hits an
  // end stop deeper than this.
  double end_stop_margin_m = 1.0e-3;
  // The controller reads the true state (force, pressures, position) instead of the rig's
  // sensors: what the tuning's "model" mode means (no noise, no quantization), without drawing
  // four normals per period that a zero sigma then discards (a sixth of a period's cost). The
  // plant, its valve deadband and lag are simulated as always; commands still go through the
  // rig's D/A.
  bool exact_sensors = false;
};

struct EpisodeResult {
  Metrics metrics;
  Trace trace;
  bool ok = true;           // finite throughout and inside the stroke
  std::string failure;      // why not, when !ok
  double simulated_s = 0.0;
};

// Closed loop: the truth parameters get the scenario's payload; f0 < 0 means the scenario's.
EpisodeResult run_closed_loop(const plant::Params& truth, controller::Controller& controller,
                              const Scenario& scenario, const EpisodeOptions& options,
                              double f0_n = -1.0);

struct OpenLoopInput {
  std::vector<double> t, u1, u2;  // commands held from t[k] to t[k+1]
};
OpenLoopInput open_loop_input_from_csv(const std::string& path);

EpisodeResult run_open_loop(const plant::Params& truth, const OpenLoopInput& input,
                            const EpisodeOptions& options, double f0_n);

}  // namespace pneuforce::sim
