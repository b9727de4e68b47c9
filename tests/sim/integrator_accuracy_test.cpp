// The spec's numerical-accuracy bar (docs/plant.md, "Numerical accuracy"): the production
// integrator stays within 0.1 N RMS of contact force and 200 Pa RMS of each pressure of the
// 10-microsecond RK4 reference on every reference scenario, in open loop and in closed loop
// under the PI baseline. The figures are printed so that docs/plant.md can quote them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/sim/episode.hpp"

namespace pneuforce::sim {
namespace {

struct Deviation {
  double force_n = 0.0, p1_pa = 0.0, p2_pa = 0.0;
};

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

Deviation compare(const EpisodeResult& reference, const EpisodeResult& production) {
  EXPECT_TRUE(reference.ok) << reference.failure;
  EXPECT_TRUE(production.ok) << production.failure;
  EXPECT_EQ(reference.trace.size(), production.trace.size());
  if (reference.trace.size() != production.trace.size() || reference.trace.size() == 0) return {1e9, 1e9, 1e9};
  return {rms_difference(reference.trace.f_true, production.trace.f_true),
          rms_difference(reference.trace.p1_true, production.trace.p1_true),
          rms_difference(reference.trace.p2_true, production.trace.p2_true)};
}

void expect_within_bar(const Deviation& d, const std::string& what) {
  std::printf("  %-28s force %.4f N   p1 %6.1f Pa   p2 %6.1f Pa\n", what.c_str(), d.force_n, d.p1_pa, d.p2_pa);
  EXPECT_LE(d.force_n, 0.1) << what;
  EXPECT_LE(d.p1_pa, 200.0) << what;
  EXPECT_LE(d.p2_pa, 200.0) << what;
}

EpisodeOptions with_integrator(const plant::IntegratorOptions& integrator, bool ideal) {
  EpisodeOptions o;
  o.rig.ideal = ideal;
  o.rig.integrator = integrator;
  o.record = true;
  return o;
}

// Closed loop under PI in the ideal rig (no noise, no valve lag or deadband): the two runs see
// the same sensors, so any difference is the integrator's.
TEST(IntegratorAccuracy, ClosedLoopPiOnEveryReferenceScenario) {
  const plant::Params truth = plant::simulated_rig_params();
  std::printf("closed loop, PI, ideal rig, production vs RK4 10 us (RMS):\n");
  for (const Scenario& scenario : reference_scenarios()) {
    controller::PiController pi(controller::PiConfig{});
    const EpisodeResult reference =
        run_closed_loop(truth, pi, scenario, with_integrator(plant::reference_integrator(), true));
    const EpisodeResult production =
        run_closed_loop(truth, pi, scenario, with_integrator(plant::IntegratorOptions{}, true));
    expect_within_bar(compare(reference, production), scenario.name);
  }
}

// Open loop: the commands PI sent on the full simulated rig (noise, quantization, lag,
// deadband) are replayed without feedback on the same rig, so the valves switch as hard as in
// closed loop but nothing corrects a drift of the integrator.
TEST(IntegratorAccuracy, OpenLoopReplayOfPiCommandsOnEveryReferenceScenario) {
  std::printf("open loop, recorded PI commands on the simulated rig, production vs RK4 10 us (RMS):\n");
  for (const Scenario& scenario : reference_scenarios()) {
    plant::Params truth = plant::simulated_rig_params();
    controller::PiController pi(controller::PiConfig{});
    const EpisodeResult recorded =
        run_closed_loop(truth, pi, scenario, with_integrator(plant::reference_integrator(), false));
    ASSERT_TRUE(recorded.ok) << recorded.failure;
    OpenLoopInput input{recorded.trace.t, recorded.trace.u1, recorded.trace.u2};
    truth[plant::ParamId::payload_kg] = scenario.payload_kg;
    const EpisodeResult reference =
        run_open_loop(truth, input, with_integrator(plant::reference_integrator(), false), scenario.f0_n);
    const EpisodeResult production =
        run_open_loop(truth, input, with_integrator(plant::IntegratorOptions{}, false), scenario.f0_n);
    expect_within_bar(compare(reference, production), scenario.name);
  }
}

}  // namespace
}  // namespace pneuforce::sim
