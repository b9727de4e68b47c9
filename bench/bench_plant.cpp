// Real-time factor of the plant: a 10 s closed-loop sine-low episode on the simulated rig under
// the PI baseline (simulated seconds per wall second, one thread), and one plant step.
#include <benchmark/benchmark.h>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/sim/episode.hpp"

using namespace pneuforce;

static void BM_ClosedLoopSineLow(benchmark::State& state) {
  const plant::Params truth = plant::simulated_rig_params();
  const sim::Scenario scenario = *sim::find_scenario("sine-low");
  sim::EpisodeOptions options;
  options.record = false;
  controller::PiController pi(controller::PiConfig{});
  double simulated = 0.0;
  for (auto _ : state) {
    auto result = sim::run_closed_loop(truth, pi, scenario, options);
    benchmark::DoNotOptimize(result.metrics.iae_ns);
    simulated += result.simulated_s;
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopSineLow)->Unit(benchmark::kMillisecond);

static void BM_PlantPeriod(benchmark::State& state) {
  const plant::Model<double> model(plant::simulated_rig_params());
  plant::Data<double> data;
  plant::reset(data, plant::initial_state(model, 50.0));
  double u = 0.05;
  for (auto _ : state) {
    plant::step(model, data, u, -u, 1.0e-3);
    u = -u;
    benchmark::DoNotOptimize(data.state.x);
  }
}
BENCHMARK(BM_PlantPeriod);

BENCHMARK_MAIN();
